#include "imurt/text/yaml.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>

#include "imurt/text/format.hpp"

namespace imurt::text {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};

// YAML's and from_chars' spellings of a float ('+' allowed, .inf/.nan as YAML writes them); nullopt for anything else.
std::optional<double> parse_float(std::string_view s) {
  bool negative = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
    if (!s.empty() && (s[0] == '+' || s[0] == '-')) return std::nullopt;
  }
  double v = 0;
  if (s == ".inf" || s == ".Inf" || s == ".INF") {
    v = std::numeric_limits<double>::infinity();
  } else if (s == ".nan" || s == ".NaN" || s == ".NAN") {
    v = std::numeric_limits<double>::quiet_NaN();
  } else {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size()) return std::nullopt;
  }
  return negative ? -v : v;
}

std::optional<std::uint64_t> parse_unsigned(std::string_view s) {
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
  if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

}  // namespace

std::string child(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string element(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

Expected<YamlReader> YamlReader::load_file(const std::string& path) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) return imurt::fail(path + ": cannot open for reading: " + std::strerror(errno), errno);
  std::string text;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) text.append(buf, n);
  if (std::ferror(f.get())) return imurt::fail(path + ": cannot read: " + std::strerror(errno), errno);
  return load_string(text, path);
}

namespace {
// yaml-cpp quotes the offending byte ("unknown escape character: \xE7"): a binary file's bytes are escaped, so that
// a message never carries control characters (or terminal escapes) to the user's terminal.
std::string printable(const std::string& s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) {
      out += c;
    } else {
      out += format("\\x%02X", u);
    }
  }
  return out;
}
}  // namespace

Expected<YamlReader> YamlReader::load_string(const std::string& text, std::string source) {
  YAML::Node root;
  try {
    root.reset(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    const std::string at =
        e.mark.line < 0 ? source : format("%s:%d:%d", source.c_str(), e.mark.line + 1, e.mark.column + 1);
    return imurt::fail(at + ": not valid YAML: " + printable(e.msg));
  } catch (const std::exception& e) {
    return imurt::fail(source + ": not valid YAML: " + e.what());
  }
  return YamlReader(root, std::move(source));
}

std::string YamlReader::where(const YAML::Node& n) const {
  YAML::Mark m = YAML::Mark::null_mark();
  try {
    m = n.Mark();
  } catch (const YAML::Exception&) {  // an invalid node (the result of a failed lookup) has no position
  }
  if (m.line < 0) return source_;
  return format("%s:%d:%d", source_.c_str(), m.line + 1, m.column + 1);
}

Unexpected YamlReader::fail(const YAML::Node& at, const std::string& key, const std::string& what) const {
  return imurt::fail(where(at) + ": " + (key.empty() ? what : key + ": " + what));
}

Expected<double> YamlReader::number(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) return fail(n, key, "expected a number");
  const auto v = parse_float(n.Scalar());
  if (!v) return fail(n, key, "expected a number, got '" + n.Scalar() + "'");
  if (!std::isfinite(*v)) return fail(n, key, "expected a finite number, got '" + n.Scalar() + "'");
  return *v;
}

Expected<std::uint64_t> YamlReader::unsigned_integer(const YAML::Node& n, const std::string& key,
                                                     std::uint64_t max) const {
  if (!n.IsScalar()) return fail(n, key, "expected an unsigned integer");
  const auto v = parse_unsigned(n.Scalar());
  if (!v || *v > max)
    return fail(n, key, "expected an unsigned integer <= " + std::to_string(max) + ", got '" + n.Scalar() + "'");
  return *v;
}

Expected<double> YamlReader::number_in(const YAML::Node& n, const std::string& key, const NumberRange& r) const {
  if (!n.IsScalar()) return fail(n, key, std::string("expected ") + r.what + " in " + range_text(r.lo, r.hi));
  const auto v = parse_float(n.Scalar());
  if (!v || !r.contains(*v)) return fail(n, key, out_of_range(n.Scalar(), r));
  return *v;
}

Expected<std::int64_t> YamlReader::integer_in(const YAML::Node& n, const std::string& key, const NumberRange& r) const {
  if (!n.IsScalar()) return fail(n, key, std::string("expected ") + r.what + " in " + range_text(r.lo, r.hi));
  std::string_view s = n.Scalar();
  const bool negative = !s.empty() && s[0] == '-';
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) s.remove_prefix(1);
  const auto u = parse_unsigned(s);
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (!u || *u > kMax) return fail(n, key, out_of_range(n.Scalar(), r));
  const std::int64_t v = negative ? -static_cast<std::int64_t>(*u) : static_cast<std::int64_t>(*u);
  if (!r.contains(static_cast<double>(v))) return fail(n, key, out_of_range(n.Scalar(), r));
  return v;
}

Expected<bool> YamlReader::boolean(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) return fail(n, key, "expected true or false");
  const std::string& s = n.Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  return fail(n, key, "expected true or false, got '" + s + "'");
}

Expected<std::string> YamlReader::string(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) return fail(n, key, "expected a string");
  return n.Scalar();
}

Status YamlReader::numbers(const YAML::Node& n, const std::string& key, std::span<double> out) const {
  if (!n.IsSequence() || n.size() != out.size())
    return fail(n, key,
                "expected a sequence of " + std::to_string(out.size()) + " numbers" +
                    (n.IsSequence() ? ", got " + std::to_string(n.size()) + " elements" : std::string{}));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto v = number(n[i], element(key, i));
    if (!v) return imurt::fail(v.error());
    out[i] = *v;
  }
  return {};
}

Status YamlReader::matrix(const YAML::Node& n, const std::string& key, std::size_t rows, std::size_t cols,
                          std::span<double> out) const {
  if (!n.IsSequence() || n.size() != rows)
    return fail(n, key,
                "expected " + std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers (row-major)" +
                    (n.IsSequence() ? ", got " + std::to_string(n.size()) + " rows" : std::string{}));
  std::vector<double> row(cols);
  for (std::size_t r = 0; r < rows; ++r) {
    const Status s = numbers(n[r], element(key, r), row);
    if (!s) return s;
    for (std::size_t c = 0; c < cols && c * rows + r < out.size(); ++c) out[c * rows + r] = row[c];
  }
  return {};
}

Status YamlReader::read_map(const YAML::Node& map, const std::string& key, const std::vector<YamlField>& fields,
                            const std::string& expected) const {
  if (!map.IsMap()) return fail(map, key, "expected " + expected);
  try {
    for (const auto& kv : map) {
      if (!kv.first.IsScalar()) return fail(kv.first, key, "expected a map with plain keys");
      const std::string& k = kv.first.Scalar();
      bool known = false;
      for (const auto& f : fields) known = known || f.name == k;
      if (!known) {
        std::string list;
        for (const auto& f : fields) list += (list.empty() ? "" : ", ") + f.name;
        return fail(kv.first, child(key, k), "unknown key (expected one of: " + list + ")");
      }
    }
    for (const auto& f : fields)
      if (!f.required.empty() && !map[f.name]) return fail(map, child(key, f.name), "missing, expected " + f.required);
    for (const auto& f : fields) {
      if (const YAML::Node v = map[f.name]) {
        const Status s = f.read(v, child(key, f.name));
        if (!s) return s;
      }
    }
  } catch (const YAML::Exception& e) {  // yaml-cpp throws on odd node shapes (e.g. aliases to itself)
    return fail(map, key, std::string("malformed: ") + e.what());
  }
  return {};
}

YamlField YamlReader::number_field(std::string name, double& out, std::string required) const {
  return {std::move(name),
          [this, &out](const YAML::Node& v, const std::string& key) { return into(out, number(v, key)); },
          std::move(required)};
}

YamlField YamlReader::number_field(std::string name, double& out, const NumberRange& r) const {
  return {std::move(name),
          [this, &out, r](const YAML::Node& v, const std::string& key) { return into(out, number_in(v, key, r)); }};
}

YamlField YamlReader::string_field(std::string name, std::string& out, std::string required) const {
  return {std::move(name),
          [this, &out](const YAML::Node& v, const std::string& key) { return into(out, string(v, key)); },
          std::move(required)};
}

YamlField YamlReader::boolean_field(std::string name, bool& out) const {
  return {std::move(name),
          [this, &out](const YAML::Node& v, const std::string& key) { return into(out, boolean(v, key)); }};
}

YamlField YamlReader::numbers_field(std::string name, std::span<double> out, std::string required) const {
  return {std::move(name), [this, out](const YAML::Node& v, const std::string& key) { return numbers(v, key, out); },
          std::move(required)};
}

YamlField YamlReader::matrix_field(std::string name, std::size_t rows, std::size_t cols, std::span<double> out,
                                   std::string required) const {
  return {
      std::move(name),
      [this, rows, cols, out](const YAML::Node& v, const std::string& key) { return matrix(v, key, rows, cols, out); },
      std::move(required)};
}

std::optional<YAML::Node> YamlReader::find(const std::string& key) const {
  try {
    YAML::Node n = root_;
    std::size_t pos = 0;
    while (pos < key.size()) {
      if (key[pos] == '[') {
        const std::size_t close = key.find(']', pos);
        if (close == std::string::npos || !n.IsSequence()) return std::nullopt;
        const auto i = parse_unsigned(std::string_view(key).substr(pos + 1, close - pos - 1));
        if (!i || *i >= n.size()) return std::nullopt;
        // Lookups on a const node (a non-const one inserts what is missing), and reset, not =: Node::operator= writes
        // through to the document.
        n.reset(std::as_const(n)[static_cast<std::size_t>(*i)]);
        pos = close + 1;
      } else {
        if (key[pos] == '.') ++pos;
        const std::size_t end = std::min(key.find_first_of(".[", pos), key.size());
        if (!n.IsMap()) return std::nullopt;
        const YAML::Node next = std::as_const(n)[key.substr(pos, end - pos)];
        if (!next) return std::nullopt;
        n.reset(next);
        pos = end;
      }
    }
    return n;
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

Unexpected YamlReader::fail_key(const std::string& key, const std::string& what) const {
  // The node of the key, else of its nearest ancestor the document has ("faults" for a default faults.stall_every_s).
  std::string k = key;
  while (!k.empty()) {
    if (const auto n = find(k)) return fail(*n, key, what);
    const std::size_t cut = k.find_last_of(".[");
    k = cut == std::string::npos ? std::string() : k.substr(0, cut);
  }
  return imurt::fail(source_ + ": " + key + ": " + what);
}

YAML::Emitter& operator<<(YAML::Emitter& e, YamlNumber n) {
  return e << yaml_number(n.value);
}

YAML::Emitter& operator<<(YAML::Emitter& e, YamlNumbers n) {
  e << YAML::Flow << YAML::BeginSeq;
  for (const double v : n.values) e << yaml_number(v);
  return e << YAML::EndSeq;
}

}  // namespace imurt::text
