// The simulated IG1-CAN: the same physical model, error model and device as the serial simulator (Generator ->
// Device, every output in wire units), sent as CAN frames per can::CanConfig (mode, node id, precision, mapping,
// rate) with a heartbeat and faults (dropped frames, error frames, a foreign node). Output: a candump -L log
// written as fast as possible, or frames on a SocketCAN interface paced in real time. The truth file has the
// serial simulator's layout (WireTruthWriter): one row per cycle, frame = ticks = the cycle index, the values the
// driver must decode, sent = 1 when all four frames went out. Runs on the calling thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "imurt/can/can.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"
#include "imurt/sim/config.hpp"

namespace imurt::sim {

struct CanFaults {
  double drop_rate = 0;           ///< probability per data frame of not being sent
  double error_every_s = 0;       ///< an error frame (bus error, error passive, lost arbitration in turn) every S s
  std::uint8_t foreign_node = 0;  ///< also send every cycle as this node id (0: none)
};

struct CanRunOptions {
  can::CanConfig can{};
  std::string candump_path;        ///< write a candump -L log here (as fast as possible) ...
  std::string iface;               ///< ... or send on this SocketCAN interface (real time)
  std::string log_iface = "can0";  ///< interface name on the log's lines
  /// Heartbeat period code as SET_CAN_HEARTBEAT takes it: 0, 1, 2, 5, 10 = 0.5, 1, 2, 5, 10 s.
  std::uint32_t heartbeat_code = 1;
  CanFaults faults{};
  std::string truth_path, motion_path;
  Nanoseconds log_start_ns = 1'700'000'000'000'000'000LL;  ///< log time (CLOCK_REALTIME ns) of the first sample
  double jitter_s = 0;  ///< log: receive delay uniform in [0, jitter_s] per cycle (the bus and the host's wake-up)
  const std::atomic<bool>* stop = nullptr;  ///< returns at the next sample once true
};

struct CanRunResult {
  std::uint64_t samples = 0;        ///< generator samples (cycles produced)
  std::uint64_t cycles_intact = 0;  ///< cycles whose four frames were all sent
  std::uint64_t frames_sent = 0;    ///< every frame written or sent (data, heartbeat, error, foreign)
  std::uint64_t frames_dropped = 0;
  std::uint64_t frames_unsent = 0;  ///< SocketCAN: refused by the interface (tx queue full, down)
  std::uint64_t error_frames = 0, foreign_frames = 0, heartbeats = 0;
  double elapsed_s = 0;
};

/// The heartbeat period of a SET_CAN_HEARTBEAT code, s (0 for an invalid code).
double heartbeat_period_s(std::uint32_t code) noexcept;

/// Runs to the configured duration (0: until *opt.stop, interface only). The error names the file, the interface
/// (with its errno text) or the setting that is wrong.
[[nodiscard]] Expected<CanRunResult> run_can_simulation(const SimConfig& cfg, const CanRunOptions& opt);

}  // namespace imurt::sim
