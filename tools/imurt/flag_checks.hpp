// Range checks of numeric flags (docs/errors.md, reliability.md "Numeric flags and config values"): CLI11
// validators that run on the text as typed, before it is converted, so that NaN, inf, a negative value for an
// unsigned option, 1e308 and a fraction for an integer are refused alike, at parse time (exit 2), with one message
// naming the flag, the value and the accepted range:
//   imurt stream: error: --duration 'nan': expected seconds in [0, 1e8] (imurt stream --help)
// Their description puts the range into --help. Shared by `imurt` and `imurtd`.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <string>

#include "imurt/text/format.hpp"

namespace imurt::cli {

/// Bounds several commands share.
inline constexpr double kMaxDurationS = 1e8;    ///< --duration, s (about 3 years; 0: until Ctrl-C)
inline constexpr double kMaxGyroScale16 = 1e5;  ///< --gyro-scale16 (the sources say 100 or 1000)
inline constexpr long long kMaxCpu = 4095;      ///< --cpu, as the daemon's key: a CPU the machine lacks is explained
/// --g: a site gravity (the surface of the Earth spans 9.76-9.84 m/s^2, calib_file::kSiteGravityMin/Max); not 1
/// (g units) nor 0. cli_options.hpp's site_gravity() adds the likely unit to the refusal.
inline constexpr text::NumberRange kSiteGravity{9.76, 9.84, "a site gravity in m/s^2"};

/// A finite number in [lo, hi]; what names the quantity and unit ("a rate in Hz", "seconds").
[[nodiscard]] CLI::Validator number_in(double lo, double hi, const std::string& what);
/// The same for a range a library states (sim::limits, the daemon's configuration).
[[nodiscard]] CLI::Validator number_in(const text::NumberRange& r);
/// number_in(r), its refusal of a number followed by hint(value) (what the value likely was: ": that is 1 g ...").
[[nodiscard]] CLI::Validator number_in(const text::NumberRange& r, std::function<std::string(double)> hint);
/// An integer in [lo, hi] (decimal, or 0x-hex when hex is true).
[[nodiscard]] CLI::Validator integer_in(long long lo, long long hi, const std::string& what, bool hex = false);
/// The same for a range a library states.
[[nodiscard]] CLI::Validator integer_in(const text::NumberRange& r, bool hex = false);
/// An unsigned integer in [0, hi], decimal (a --seed: every 64-bit value is one; "-1" is refused, not wrapped).
[[nodiscard]] CLI::Validator unsigned_in(std::uint64_t hi, const std::string& what);
/// A number as number_in() checks it, or a ratio "A/B" of two (imu_tk's scale guesses: "1/6258").
[[nodiscard]] CLI::Validator ratio_in(double lo, double hi, const std::string& what);
/// v, or the word `word` ("auto").
[[nodiscard]] CLI::Validator or_word(const std::string& word, const CLI::Validator& v);
/// One of the listed integers ("--baud '1000': expected a baud rate, one of 9600, 19200, ...").
[[nodiscard]] CLI::Validator integer_one_of(std::initializer_list<long long> values, const std::string& what);

/// The message of a CLI11 parse error for the user: a validator's refusal "--rate: 'x': expected ..." becomes
/// "--rate 'x': expected ..."; other messages are returned as they are.
[[nodiscard]] std::string validation_text(const CLI::ParseError& e);

}  // namespace imurt::cli
