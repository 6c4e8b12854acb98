// Parsing of option values shared by `imurt stream`, `record` and `replay`. A bad value is the user's input, so the
// error names the flag's value and what was expected, for the command to print after its prefix.
#pragma once

#include <cstdint>
#include <string>

#include "imurt/core/expected.hpp"
#include "imurt/lpbus/lpbus.hpp"

namespace imurt::cli {

/// "0x11BAB" / "11bab" -> mask. Fails (the error says what was expected) on junk, empty, or bits above 16.
[[nodiscard]] Expected<std::uint32_t> parse_mask(const std::string& text);
/// "i" | "ii" | "auto" (upper case accepted for i and ii).
[[nodiscard]] Expected<lpbus::GyroSource> parse_gyro(const std::string& text);

}  // namespace imurt::cli
