#include "imurt/text/format.hpp"

#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>

namespace imurt::text {

std::string shortest(double v) {
  char buf[32];  // the longest shortest form, "-2.2250738585072014e-308", is 24 characters
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string yaml_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = shortest(v);
  const auto e = s.find('e');
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

std::string format(const char* fmt, ...) {
  std::va_list args;
  std::va_list again;
  va_start(args, fmt);
  va_copy(again, args);
  char small[256];  // most messages fit: one vsnprintf call
  const int n = std::vsnprintf(small, sizeof small, fmt, args);
  va_end(args);
  std::string out;
  if (n >= 0 && static_cast<std::size_t>(n) < sizeof small) {
    out.assign(small, static_cast<std::size_t>(n));
  } else if (n > 0) {
    out.resize(static_cast<std::size_t>(n));
    std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  }
  va_end(again);
  return out;
}

std::string number_text(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e7) return format("%.0f", v);
  // %g with a plain exponent: "1e+08" -> "1e8", "1e-05" -> "1e-5".
  char b[40];
  std::snprintf(b, sizeof b, "%g", v);
  // A whole number %g would round (4294967295 -> 4.29497e+09) is written in full: a bound is shown exactly.
  if (v == std::floor(v) && std::abs(v) < 1e16 && std::strtod(b, nullptr) != v) return format("%.0f", v);
  char out[40];
  std::size_t o = 0;
  for (std::size_t i = 0; b[i] != '\0' && o + 1 < sizeof out; ++i) {
    out[o++] = b[i];
    if (b[i] != 'e') continue;
    ++i;
    if (b[i] == '-') out[o++] = '-';
    if (b[i] == '-' || b[i] == '+') ++i;
    while (b[i] == '0' && b[i + 1] != '\0') ++i;
    --i;
  }
  out[o] = '\0';
  return out;
}

std::string range_text(double lo, double hi) {
  return format("[%s, %s]", number_text(lo).c_str(), number_text(hi).c_str());
}

std::string out_of_range(const std::string& value, const NumberRange& r) {
  return format("'%s': expected %s in %s", value.c_str(), r.what, range_text(r.lo, r.hi).c_str());
}

}  // namespace imurt::text
