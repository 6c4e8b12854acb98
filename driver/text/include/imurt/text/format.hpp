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

/// printf into a std::string of any length; the compiler checks the arguments against fmt.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace imurt::text
