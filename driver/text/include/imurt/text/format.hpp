// Number and printf-style formatting into std::string. Not real-time code (allocates).
#pragma once

#include <string>

namespace imurt::text {

/// The shortest text that reads back as the same double (std::to_chars): "0.0021", "1e-05", "1.5707963267948966",
/// "-0", "inf", "nan". Locale independent.
std::string shortest(double v);

/// shortest() as a YAML float: exponent forms get a mantissa dot ("1.0e-05", not "1e-05"), because YAML 1.1 readers
/// (PyYAML) take "1e-05" for a string; non-finite values are spelled .inf, -.inf, .nan. Reads back bit exact.
std::string yaml_number(double v);

/// The accepted range of a numeric flag or configuration key (docs/reliability.md, "Numeric flags and config
/// values"): a finite value in [lo, hi]; what names the quantity and its unit ("a rate in Hz", "seconds").
struct NumberRange {
  double lo, hi;
  const char* what;
  [[nodiscard]] constexpr bool contains(double v) const noexcept { return v >= lo && v <= hi; }  // false for NaN
};

/// "[lo, hi]" as messages and --help show it: whole numbers below 1e7 in full, others as %g with a plain exponent
/// ("[1, 1000]", "[0.001, 35]", "[0, 1e8]", "[1e-9, 1]"); a whole number %g would round is written in full
/// ("4294967295").
std::string range_text(double lo, double hi);
/// One number the same way ("1e6", "0.5", "255").
std::string number_text(double v);
/// "'VALUE': expected WHAT in [LO, HI]": the message of a value outside r (value as the user wrote it).
std::string out_of_range(const std::string& value, const NumberRange& r);

/// printf into a std::string of any length; the compiler checks the arguments against fmt.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace imurt::text
