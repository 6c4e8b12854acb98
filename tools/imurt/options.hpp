// Parsing of option values shared by `imurt stream`, `record` and `replay`. A bad value is the user's input, so the
// error names the flag's value and what was expected, for the command to print after its prefix.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "imurt/core/expected.hpp"
#include "imurt/lpbus/lpbus.hpp"

namespace imurt::cli {

/// "0x11BAB" / "11bab" -> mask. Fails (the error says what was expected) on junk, empty, or bits above 16.
[[nodiscard]] Expected<std::uint32_t> parse_mask(const std::string& text);
/// --mask checked at parse time with parse_mask(): "--mask 'zz': expected a transmit mask, hex in [0x1, 0x1FFFF]".
[[nodiscard]] CLI::Validator transmit_mask();
/// "i" | "ii" | "auto" (upper case accepted for i and ii).
[[nodiscard]] Expected<lpbus::GyroSource> parse_gyro(const std::string& text);

/// Rule 6 (docs/reliability.md): the EuRoC CSV that stream and replay write carries acc and gyro; a transmit mask
/// without acc raw (bit 0), or without the gyro asked for (gyro I raw bit 2, gyro II raw bit 3), would give columns of
/// zeros. Fails naming what is missing ("transmit mask 0x1 has no gyro I or II raw output (bits 2, 3)").
[[nodiscard]] Status check_csv_outputs(std::uint32_t mask, lpbus::GyroSource gyro);

/// --mask, --precision, --angles of a raw LPBUS dump (a file without a capture header, e.g. `imurt sim --out --raw`
/// or a third-party logger's): how the device was configured.
struct RawDumpFlags {
  std::string mask, angles;
  int precision = 0;
  [[nodiscard]] bool given() const noexcept { return !mask.empty() || precision != 0 || !angles.empty(); }
};
/// Adds the three options to cmd.
void add_raw_dump_options(CLI::App& cmd, RawDumpFlags& f);
/// The data format they give (nullopt when none was given); fails naming the flag when only some are given or the
/// mask is not one. The angle unit defaults to degrees, the device's power-up unit.
[[nodiscard]] Expected<std::optional<lpbus::DataFormat>> raw_dump_format(const RawDumpFlags& f);

}  // namespace imurt::cli
