// The IG1-CAN flags (can_options.hpp).
#include "can_options.hpp"
#include "flag_checks.hpp"

#include <charconv>
#include <cstdio>

namespace imurt::cli {

namespace {
// Decimal or 0x-hex unsigned number, all of the text.
bool parse_uint(const std::string& text, std::uint32_t& out) {
  std::string_view t = text;
  int base = 10;
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) {
    t.remove_prefix(2);
    base = 16;
  }
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), out, base);
  return !t.empty() && ec == std::errc() && end == t.data() + t.size();
}
}  // namespace

void add_can_options(CLI::App& cmd, CanFlags& f) {
  cmd.add_option("--can-mode", f.mode,
                 "CAN output mode: canopen (TPDO1-4 at 0x180/0x280/0x380/0x480 + node id) or "
                 "sequential (start id + node id .. + 3)")
      ->capture_default_str();
  cmd.add_option("--can-node-id", f.node_id, "CAN node id (the IMU id), 1..127")
      ->check(integer_in(1, 127, "a CAN node id", true))
      ->capture_default_str();
  cmd.add_option("--can-start-id", f.start_id, "Sequential mode: the start id (0x-hex or decimal), 0..0x7FF")
      ->check(integer_in(0, 0x7FF, "an 11-bit CAN id", true))
      ->capture_default_str();
  cmd.add_option("--can-precision", f.precision,
                 "CAN data precision: 16 (int16, 4 channels per frame) or 32 "
                 "(float32, 2 per frame, channels 1-8 only)")
      ->check(integer_one_of({16, 32}, "a CAN data precision in bits"))
      ->capture_default_str();
  cmd.add_option("--can-mapping", f.mapping,
                 "Channel mapping C1,...,C16 (IG1 codes 0-45, fewer than 16 fill with 0; default 1,2,3,7,8,9,45: acc "
                 "raw, gyro I raw, temperature)");
  cmd.add_option("--can-scales", f.scales,
                 "16-bit scales KEY=VALUE,... on top of the LPBUS ones (keys: acc, gyro, mag, or an output such as "
                 "acc_raw, gyro_i_raw, angular_velocity, quaternion, temperature)");
  cmd.add_option("--gyro-unit", f.gyro_unit, "Unit of the device's gyro and Euler outputs: deg or rad")
      ->capture_default_str();
}

CLI::Validator can_heartbeat_code() {
  return integer_one_of({0, 1, 2, 5, 10}, "a heartbeat code");
}

const char* given_can_flag(const CLI::App& cmd) {
  for (const char* f : {"--can-mode", "--can-node-id", "--can-start-id", "--can-precision", "--can-mapping",
                        "--can-scales", "--gyro-unit"}) {
    if (cmd.count(f) > 0) return f;
  }
  return nullptr;
}

Expected<can::CanConfig> can_config(const CanFlags& f, std::uint32_t rate_hz) {
  can::CanConfig c;
  if (f.mode == "canopen") {
    c.mode = can::Mode::kCanOpen;
  } else if (f.mode == "sequential") {
    c.mode = can::Mode::kSequential;
  } else {
    return fail("--can-mode '" + f.mode + "': expected canopen or sequential");
  }
  std::uint32_t node = 0;
  if (!parse_uint(f.node_id, node) || node < 1 || node > 127)
    return fail("--can-node-id '" + f.node_id + "': expected 1..127");
  c.node_id = static_cast<std::uint8_t>(node);
  if (!parse_uint(f.start_id, c.start_id) || c.start_id > can::kSffMask)
    return fail("--can-start-id '" + f.start_id + "': expected 0..0x7FF (0x-hex or decimal)");
  if (f.precision == "16") {
    c.precision = can::Precision::k16;
  } else if (f.precision == "32") {
    c.precision = can::Precision::k32;
  } else {
    return fail("--can-precision '" + f.precision + "': expected 16 or 32");
  }
  if (f.gyro_unit == "deg") {
    c.gyro_unit = can::GyroUnit::kDeg;
  } else if (f.gyro_unit == "rad") {
    c.gyro_unit = can::GyroUnit::kRad;
  } else {
    return fail("--gyro-unit '" + f.gyro_unit + "': expected deg or rad");
  }
  c.scales16 = can::default_scales16(c.gyro_unit);
  if (!f.mapping.empty()) {
    auto m = can::parse_mapping(f.mapping);
    if (!m) return fail(std::move(m).error());
    c.mapping = *m;
  }
  if (!f.scales.empty()) {
    if (Status s = can::parse_scales(f.scales, c.scales16); !s) return fail(std::move(s).error());
  }
  c.rate_hz = rate_hz;
  if (Status s = can::validate(c); !s) return fail(std::move(s).error());
  return c;
}

std::string describe(const can::CanConfig& cfg) {
  char start[24] = "";
  if (cfg.mode == can::Mode::kSequential) std::snprintf(start, sizeof start, " (start id 0x%X)", cfg.start_id);
  char head[96];
  std::snprintf(head, sizeof head, "%s node %u%s, %d-bit, %u Hz, gyro in %s; ",
                cfg.mode == can::Mode::kCanOpen ? "CANopen" : "sequential", static_cast<unsigned>(cfg.node_id), start,
                cfg.precision == can::Precision::k16 ? 16 : 32, cfg.rate_hz,
                cfg.gyro_unit == can::GyroUnit::kDeg ? "deg/s" : "rad/s");
  return head + can::describe_feeds(cfg);
}

}  // namespace imurt::cli
