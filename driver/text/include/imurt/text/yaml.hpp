// YAML reading and writing over yaml-cpp, for files people edit (calibration files, simulator configurations).
// Reading: a YamlReader holds a parsed document and the name its messages start with; every getter returns the value
// or an Error "SOURCE:LINE:COLUMN: KEY: WHAT" that names the node's position (1-based, from yaml-cpp's Mark), the key
// path ("acc.K[1]") and what was expected. yaml-cpp exceptions never escape. Writing: `e << YamlNumber{v}` emits the
// shortest round-trip text in the flavour PyYAML reads as a float (format.hpp, yaml_number).
// Not real-time code (allocates).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/text/format.hpp"

namespace imurt::text {

/// Key paths in messages: child("acc", "K") is "acc.K" (just "K" below the root), element("acc.K", 1) is "acc.K[1]".
std::string child(const std::string& parent, const std::string& key);
std::string element(const std::string& parent, std::size_t index);

/// One key of a map read by YamlReader::read_map.
struct YamlField {
  std::string name;
  /// Reads the value; key is its full path ("acc.K").
  std::function<Status(const YAML::Node& value, const std::string& key)> read;
  /// Non-empty: the key is required, and a missing one fails with "KEY: missing, expected <required>".
  std::string required = {};
};

/// The Status of a getter whose value is stored: `return into(cfg.rate_hz, reader.number(v, key));`. The value is
/// converted with static_cast (the getter has checked its range).
template <class T, class U>
Status into(T& out, Expected<U> value) {
  if (!value) return fail(std::move(value).error());
  out = static_cast<T>(std::move(value).value());
  return {};
}

class YamlReader {
 public:
  /// Reads and parses a file; messages start with path. Errors: "PATH: cannot open for reading: REASON" (code =
  /// errno), "PATH:LINE:COLUMN: not valid YAML: WHAT".
  static Expected<YamlReader> load_file(const std::string& path);
  /// Parses text; source names it in messages (a file name, "config").
  static Expected<YamlReader> load_string(const std::string& text, std::string source);

  /// The document (a null node for an empty one).
  [[nodiscard]] const YAML::Node& root() const noexcept { return root_; }
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

  /// "SOURCE:LINE:COLUMN" of n; just "SOURCE" when n has no position.
  [[nodiscard]] std::string where(const YAML::Node& n) const;
  /// The error "WHERE(at): KEY: WHAT" ("WHERE(at): WHAT" for an empty key).
  [[nodiscard]] Unexpected fail(const YAML::Node& at, const std::string& key, const std::string& what) const;

  /// A finite number (decimal, exponent form; NaN and inf are refused).
  [[nodiscard]] Expected<double> number(const YAML::Node& n, const std::string& key) const;
  /// An unsigned integer <= max: decimal, or hexadecimal with 0x.
  [[nodiscard]] Expected<std::uint64_t> unsigned_integer(const YAML::Node& n, const std::string& key,
                                                         std::uint64_t max) const;
  /// A finite number in r; otherwise (NaN, inf, not a number, outside r) "KEY: 'TEXT': expected WHAT in [LO, HI]",
  /// TEXT as written.
  [[nodiscard]] Expected<double> number_in(const YAML::Node& n, const std::string& key, const NumberRange& r) const;
  /// An integer in r (decimal with an optional sign, or 0x-hex); errors as number_in's.
  [[nodiscard]] Expected<std::int64_t> integer_in(const YAML::Node& n, const std::string& key,
                                                  const NumberRange& r) const;
  /// true, True, yes / false, False, no.
  [[nodiscard]] Expected<bool> boolean(const YAML::Node& n, const std::string& key) const;
  /// Any scalar, as written.
  [[nodiscard]] Expected<std::string> string(const YAML::Node& n, const std::string& key) const;
  /// A sequence of exactly out.size() finite numbers into out.
  [[nodiscard]] Status numbers(const YAML::Node& n, const std::string& key, std::span<double> out) const;
  /// A rows x cols matrix written row by row ("[[1, 0], [0, 1]]": rows sequences of cols finite numbers), into out
  /// (rows * cols values) in column-major order, the layout of an Eigen matrix: `{m.data(), 9}` for a Matrix3d.
  [[nodiscard]] Status matrix(const YAML::Node& n, const std::string& key, std::size_t rows, std::size_t cols,
                              std::span<double> out) const;
  /// Fields for read_map that store what the getter above reads into out (which must outlive the read_map call).
  [[nodiscard]] YamlField number_field(std::string name, double& out, std::string required = {}) const;
  [[nodiscard]] YamlField number_field(std::string name, double& out, const NumberRange& r) const;
  [[nodiscard]] YamlField string_field(std::string name, std::string& out, std::string required = {}) const;
  [[nodiscard]] YamlField boolean_field(std::string name, bool& out) const;
  [[nodiscard]] YamlField numbers_field(std::string name, std::span<double> out, std::string required = {}) const;
  [[nodiscard]] YamlField matrix_field(std::string name, std::size_t rows, std::size_t cols, std::span<double> out,
                                       std::string required = {}) const;
  /// An unsigned integer <= max into an integer type that holds max.
  template <class Int>
  [[nodiscard]] YamlField unsigned_field(std::string name, Int& out, std::uint64_t max) const {
    return {std::move(name), [this, &out, max](const YAML::Node& v, const std::string& key) {
              return into(out, unsigned_integer(v, key, max));
            }};
  }
  /// An integer in r (integer_in) into an integer type that holds r.
  template <class Int>
  [[nodiscard]] YamlField integer_field(std::string name, Int& out, const NumberRange& r) const {
    return {std::move(name),
            [this, &out, r](const YAML::Node& v, const std::string& key) { return into(out, integer_in(v, key, r)); }};
  }
  /// A map whose keys are among fields: an unknown key fails ("KEY.k: unknown key (expected one of: ...)"), then a
  /// missing required one, then each present field is read, in the order of fields. expected says what the map is
  /// when the node is not one ("expected <expected>").
  [[nodiscard]] Status read_map(const YAML::Node& map, const std::string& key, const std::vector<YamlField>& fields,
                                const std::string& expected = "a map") const;

  /// The node at a key path of the document ("acc.T", "acc.bias_instability[0].tau"); nullopt when it has none.
  [[nodiscard]] std::optional<YAML::Node> find(const std::string& key) const;
  /// fail() at the node of a key path (a check across values that names the one at fault), or of its nearest ancestor
  /// the document has; "SOURCE: KEY: WHAT" when it has none.
  [[nodiscard]] Unexpected fail_key(const std::string& key, const std::string& what) const;

 private:
  // YAML::Node has reference semantics and no move constructor: a copy shares the document.
  YamlReader(const YAML::Node& root, std::string source) : root_(root), source_(std::move(source)) {}
  YAML::Node root_;
  std::string source_;
};

/// `e << YamlNumber{v}`: v as yaml_number() (yaml-cpp's own double output has a fixed precision: 0.0021 comes out as
/// 0.0020999999999999999).
struct YamlNumber {
  double value;
};
YAML::Emitter& operator<<(YAML::Emitter& e, YamlNumber n);

/// `e << YamlNumbers{v}`: a flow sequence "[a, b, c]" of yaml_number()s.
struct YamlNumbers {
  std::span<const double> values;
};
YAML::Emitter& operator<<(YAML::Emitter& e, YamlNumbers n);

}  // namespace imurt::text
