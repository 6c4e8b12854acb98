// Fault injection on the device's output byte stream, with exact counts so tests can compare them with the
// driver's counters. Faults hit data frames only unless FaultConfig::affect_replies. Time t is real time (s) since
// the start of the run. Deterministic for a seed (its own random stream). Not thread-safe.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "imurt/sim/config.hpp"
#include "imurt/sim/random.hpp"

namespace imurt::sim {

struct FaultCounters {
  std::uint64_t frames_total = 0;      ///< data frames the device produced while connected
  std::uint64_t frames_intact = 0;     ///< ... written byte for byte unchanged
  std::uint64_t frames_corrupted = 0;  ///< ... written with at least one flipped or dropped byte
  /// ... of which the damage still leaves a valid LPBUS frame (the 16-bit additive checksum cannot see it, e.g. two
  /// bit flips that change a data byte and the checksum by the same amount): a receiver must accept those.
  std::uint64_t frames_undetectable = 0;
  std::uint64_t frames_stalled = 0;  ///< ... not written because of a stall
  std::uint64_t frames_unsent = 0;   ///< ... not (fully) written because the transport refused them (pty full)
  std::uint64_t replies_total = 0, replies_corrupted = 0;
  std::uint64_t bit_errors = 0;  ///< bytes with one flipped bit
  std::uint64_t bytes_dropped_random = 0;
  std::uint64_t bytes_dropped_xonxoff = 0;
  std::uint64_t garbage_bursts = 0, garbage_bytes = 0;
  std::uint64_t stalls = 0;
  std::uint64_t disconnects = 0, reappears = 0;
  std::uint64_t reappears_foreign = 0;  ///< reappears as another unit (FaultConfig::reappear_serial)
  std::uint64_t reboots = 0;            ///< sensor reboots with the link kept open (reboot_every_s)
  std::uint64_t bytes_garbled = 0;      ///< bytes sent garbled by the wrong baud (baud_mismatch)
  /// Live runs: CLOCK_MONOTONIC (ns) of each reappearance (the new pty and symlink exist) and of each reboot, so a
  /// test on the same host can measure the driver's recovery. File runs: empty.
  std::vector<std::int64_t> reappear_mono_ns, reboot_mono_ns;
};

/// What happened to one frame.
enum class FrameFate : std::uint8_t { kIntact, kCorrupted, kStalled, kUnsent };
const char* fate_name(FrameFate f) noexcept;

class FaultInjector {
 public:
  FaultInjector(const FaultConfig& cfg, std::uint64_t seed);

  /// Passes one frame (data or reply) produced at real time t to out, applying the faults due. Garbage bursts
  /// scheduled before t are written first (between frames).
  FrameFate process(std::span<const std::uint8_t> frame, double t, bool is_data, std::vector<std::uint8_t>& out);

  /// Corrects the accounting when the transport could not write a processed frame (counted kUnsent).
  void mark_unsent(FrameFate was);

  [[nodiscard]] bool in_stall(double t) const noexcept;
  [[nodiscard]] const FaultCounters& counters() const noexcept { return c_; }
  FaultCounters& counters() noexcept { return c_; }
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// The last frame process() returned kCorrupted for still parses as one valid frame (see frames_undetectable).
  [[nodiscard]] bool last_undetectable() const noexcept { return last_undetectable_; }
  /// baud_mismatch: garbles bytes in place as a receiver at the wrong baud reads them (random bytes, never the
  /// LPBUS start byte 0x3A: nothing intelligible); counted in bytes_garbled. No-op otherwise.
  void garble(std::span<std::uint8_t> bytes) noexcept;

 private:
  std::uint64_t next_gap(double p) noexcept;  // bytes until the next event of per-byte probability p
  FaultConfig cfg_;
  Rng rng_;
  FaultCounters c_;
  bool active_ = false;
  std::uint64_t to_bit_error_ = 0, to_drop_ = 0;
  double next_garbage_t_ = 0;
  std::int64_t last_stall_ = -1;
  bool last_undetectable_ = false;
};

/// Fault log as YAML (every counter, plus the configuration that produced it).
std::string fault_log_yaml(const FaultCounters& c, const FaultConfig& cfg);

}  // namespace imurt::sim
