// Option value parsing (options.hpp).
#include "options.hpp"

#include <cctype>
#include <cstdio>
#include <cstdlib>

#include "flag_checks.hpp"

namespace imurt::cli {

Expected<std::uint32_t> parse_mask(const std::string& text) {
  std::string t = text;
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) t = t.substr(2);
  if (t.empty() || t.size() > 8)
    return fail("transmit mask '" + text + "': expected a hexadecimal bitmask such as 0x10005");
  for (char c : t) {
    if (!std::isxdigit(static_cast<unsigned char>(c)))
      return fail("transmit mask '" + text + "': '" + std::string(1, c) + "' is not a hexadecimal digit");
  }
  const auto v = static_cast<std::uint32_t>(std::strtoul(t.c_str(), nullptr, 16));
  if (v == 0 || v >= (1u << lpbus::kOutputCount))
    return fail("transmit mask '" + text + "': expected a non-empty mask of bits 0-16 (0x1 .. 0x1FFFF)");
  return v;
}

CLI::Validator transmit_mask() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (parse_mask(s)) return {};
        return "'" + s + "': expected a transmit mask, hex in [0x1, 0x1FFFF]";
      },
      "hex in [0x1, 0x1FFFF]");
}

Expected<lpbus::GyroSource> parse_gyro(const std::string& text) {
  if (text == "i" || text == "I") return lpbus::GyroSource::kGyrI;
  if (text == "ii" || text == "II") return lpbus::GyroSource::kGyrII;
  if (text == "auto") return lpbus::GyroSource::kAuto;
  return fail("--gyro '" + text + "': expected i, ii or auto");
}

void add_raw_dump_options(CLI::App& cmd, RawDumpFlags& f) {
  cmd.add_option("--mask", f.mask, "raw LPBUS dumps: transmit mask, hex (e.g. 1080D)")->check(transmit_mask());
  cmd.add_option("--precision", f.precision, "raw LPBUS dumps: 16 or 32")
      ->check(integer_one_of({16, 32}, "a data precision in bits"));
  cmd.add_option("--angles", f.angles, "raw LPBUS dumps: gyro unit deg or rad (default deg, the power-up unit)")
      ->check(CLI::IsMember({"deg", "rad"}));
}

Expected<std::optional<lpbus::DataFormat>> raw_dump_format(const RawDumpFlags& f) {
  if (!f.given()) return std::optional<lpbus::DataFormat>{};
  if (f.mask.empty() || f.precision == 0) return fail("a raw LPBUS dump needs both --mask HEX and --precision 16|32");
  const auto m = parse_mask(f.mask);
  if (!m) return fail("--mask: " + m.error().message);
  lpbus::DataFormat df;
  df.mask = *m;
  df.precision32 = f.precision == 32;
  df.radians = f.angles == "rad";
  return std::optional<lpbus::DataFormat>(df);
}

Status check_csv_outputs(std::uint32_t mask, lpbus::GyroSource gyro) {
  const auto has = [mask](int bit) { return ((mask >> bit) & 1u) != 0; };
  std::string missing;
  if (!has(lpbus::kAccRaw)) missing = "acc raw output (bit 0)";
  const bool gyro_ok = gyro == lpbus::GyroSource::kGyrI    ? has(lpbus::kGyrIRaw)
                       : gyro == lpbus::GyroSource::kGyrII ? has(lpbus::kGyrIIRaw)
                                                           : has(lpbus::kGyrIRaw) || has(lpbus::kGyrIIRaw);
  if (!gyro_ok) {
    if (!missing.empty()) missing += " and no ";
    missing += gyro == lpbus::GyroSource::kGyrI    ? "gyro I raw output (bit 2; --gyro i)"
               : gyro == lpbus::GyroSource::kGyrII ? "gyro II raw output (bit 3; --gyro ii)"
                                                   : "gyro I or II raw output (bits 2, 3)";
  }
  if (missing.empty()) return {};
  char m[16];
  std::snprintf(m, sizeof m, "%X", mask);
  return fail(std::string("transmit mask 0x") + m + " has no " + missing +
              ": the CSV's columns would be zeros, not measurements");
}

}  // namespace imurt::cli
