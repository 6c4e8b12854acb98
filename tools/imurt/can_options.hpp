// The IG1-CAN flags shared word for word by `imurt stream`, `replay` and `sim` (docs/can.md): --can-mode,
// --can-node-id, --can-start-id, --can-precision, --can-mapping, --can-scales, --gyro-unit. Checked here, not by
// CLI11, so that every bad value is refused the same way: "imurt <cmd>: error: --can-node-id 200: expected
// 1..127", exit 1 (docs/errors.md).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "imurt/can/can.hpp"
#include "imurt/core/expected.hpp"

namespace imurt::cli {

struct CanFlags {
  std::string mode = "canopen";
  std::string node_id = "1";
  std::string start_id = "0x514";
  std::string precision = "16";
  std::string mapping;  ///< empty: the default mapping (acc raw, gyro I raw, temperature)
  std::string scales;   ///< empty: the LPBUS 16-bit scales of the gyro unit
  std::string gyro_unit = "deg";
};

/// The --can-* options; --can-node-id, --can-start-id and --can-precision are range-checked at parse time.
void add_can_options(CLI::App& cmd, CanFlags& f);
/// --can-heartbeat: a SET_CAN_HEARTBEAT code (0, 1, 2, 5, 10 = 0.5, 1, 2, 5, 10 s).
[[nodiscard]] CLI::Validator can_heartbeat_code();
/// The first --can-* flag (of add_can_options) given on cmd, or nullptr: for refusing them where they do not apply.
const char* given_can_flag(const CLI::App& cmd);
/// The configuration the flags describe at `rate_hz` (checked by can::validate); the error names the flag.
[[nodiscard]] Expected<can::CanConfig> can_config(const CanFlags& f, std::uint32_t rate_hz);
/// One line for logs and CSV comments: "CANopen node 1, 16-bit, 100 Hz; acc: acc raw (channels 1,2,3), ...".
std::string describe(const can::CanConfig& cfg);

}  // namespace imurt::cli
