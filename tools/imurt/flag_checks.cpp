// Range checks of numeric flags (flag_checks.hpp).
#include "flag_checks.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <utility>
#include <vector>

#include "imurt/text/format.hpp"

namespace imurt::cli {

namespace {

std::string refused(const std::string& value, const std::string& what, const std::string& range) {
  return "'" + value + "': expected " + what + " " + range;
}

// The whole text as a double (strtod's spellings, "nan" and "inf" included: the caller refuses them).
bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// The whole text as an integer: optional sign, decimal digits (or 0x-hex), no overflow.
bool parse_integer(const std::string& s, bool hex, long long& out) {
  std::string_view t = s;
  bool negative = false;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
    negative = t[0] == '-';
    t.remove_prefix(1);
  }
  int base = 10;
  if (hex && t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) {
    t.remove_prefix(2);
    base = 16;
  }
  if (t.empty()) return false;
  for (const char c : t) {
    const bool digit = c >= '0' && c <= '9';
    const bool hexdigit = (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
    if (!digit && !(base == 16 && hexdigit)) return false;
  }
  errno = 0;
  const std::string digits(t);
  const long long v = std::strtoll(digits.c_str(), nullptr, base);
  if (errno == ERANGE) return false;
  out = negative ? -v : v;
  return true;
}

}  // namespace

CLI::Validator number_in(const text::NumberRange& r) {
  return number_in(r.lo, r.hi, r.what);
}

CLI::Validator number_in(const text::NumberRange& r, std::function<std::string(double)> hint) {
  const CLI::Validator range = number_in(r);
  return CLI::Validator(
      [range, hint = std::move(hint)](std::string& s) -> std::string {
        std::string text = s;
        std::string refusal = range(text);
        double v = 0;
        if (!refusal.empty() && parse_double(s, v)) refusal += hint(v);
        return refusal;
      },
      range.get_description());
}

CLI::Validator number_in(double lo, double hi, const std::string& what) {
  const std::string range = text::range_text(lo, hi);
  return CLI::Validator(
      [lo, hi, what, range](std::string& s) -> std::string {
        double v = 0;
        if (!parse_double(s, v) || !std::isfinite(v) || v < lo || v > hi) return refused(s, what, "in " + range);
        return {};
      },
      "in " + range);
}

CLI::Validator integer_in(long long lo, long long hi, const std::string& what, bool hex) {
  const std::string range = text::range_text(static_cast<double>(lo), static_cast<double>(hi));
  return CLI::Validator(
      [lo, hi, what, hex, range](std::string& s) -> std::string {
        long long v = 0;
        if (!parse_integer(s, hex, v) || v < lo || v > hi) return refused(s, what, "in " + range);
        return {};
      },
      "in " + range);
}

CLI::Validator integer_in(const text::NumberRange& r, bool hex) {
  return integer_in(static_cast<long long>(r.lo), static_cast<long long>(r.hi), r.what, hex);
}

CLI::Validator unsigned_in(std::uint64_t hi, const std::string& what) {
  const std::string range = "[0, " + std::to_string(hi) + "]";
  return CLI::Validator(
      [hi, what, range](std::string& s) -> std::string {
        bool digits = !s.empty() && s.size() <= 20;
        for (const char c : s) digits = digits && c >= '0' && c <= '9';
        errno = 0;
        const unsigned long long v = digits ? std::strtoull(s.c_str(), nullptr, 10) : 0;
        if (!digits || errno == ERANGE || v > hi) return refused(s, what, "in " + range);
        return {};
      },
      "in " + range);
}

CLI::Validator ratio_in(double lo, double hi, const std::string& what) {
  const std::string range = text::range_text(lo, hi);
  return CLI::Validator(
      [lo, hi, what, range](std::string& s) -> std::string {
        double v = 0;
        const std::size_t slash = s.find('/');
        if (slash == std::string::npos) {
          if (!parse_double(s, v)) v = NAN;
        } else {
          double a = 0, b = 0;
          v = parse_double(s.substr(0, slash), a) && parse_double(s.substr(slash + 1), b) && b != 0 ? a / b : NAN;
        }
        if (!std::isfinite(v) || v < lo || v > hi) return refused(s, what + " (or a ratio A/B)", "in " + range);
        return {};
      },
      "in " + range);
}

CLI::Validator or_word(const std::string& word, const CLI::Validator& v) {
  return CLI::Validator(
      [word, v](std::string& s) -> std::string {
        if (s == word) return {};
        std::string msg = v(s);
        const std::size_t at = msg.find(": expected ");
        if (!msg.empty() && at != std::string::npos) msg.insert(at + 11, word + " or ");
        return msg;
      },
      word + " or " + v.get_description());
}

CLI::Validator integer_one_of(std::initializer_list<long long> values, const std::string& what) {
  const std::vector<long long> set(values);
  std::string list;
  for (std::size_t i = 0; i < set.size(); ++i)
    list += (i == 0 ? "" : (i + 1 == set.size() ? " or " : ", ")) + std::to_string(set[i]);
  return CLI::Validator(
      [set, what, list](std::string& s) -> std::string {
        long long v = 0;
        if (parse_integer(s, false, v))
          for (const long long x : set)
            if (x == v) return {};
        return refused(s, what + ",", "one of " + list);
      },
      "one of " + list);
}

std::string validation_text(const CLI::ParseError& e) {
  std::string what = e.what();
  if (dynamic_cast<const CLI::ValidationError*>(&e) == nullptr) return what;
  const std::size_t at = what.find(": '");
  if (at != std::string::npos && what.rfind('-', 0) == 0) what.replace(at, 2, " ");
  return what;
}

}  // namespace imurt::cli
