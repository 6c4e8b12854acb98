// header.stamp of the published messages (docs/daemon.md, "Clock"): the sample's acquisition time, i.e. its sensor
// time mapped onto CLOCK_MONOTONIC by the driver's clock mapper, moved onto CLOCK_REALTIME by one offset measured
// when the daemon starts, and never going backwards: a stamp at or before the previous one (a sensor reset, a
// reconnect whose mapping restarts a little earlier) becomes the previous one + 1 ns, and is counted. A fixed offset
// keeps the stamps as smooth as the monotonic clock: a later step of the wall clock (NTP, an operator) does not make
// them jump. One thread (the IMU's publisher thread); no allocation, no syscall.
#pragma once

#include <time.h>

#include <cstdint>
#include <limits>

#include "imurt/core/types.hpp"

namespace imurt::daemon {

/// CLOCK_REALTIME - CLOCK_MONOTONIC now, ns (the midpoint of two realtime reads around one monotonic read).
inline Nanoseconds realtime_offset_now() noexcept {
  auto ns = [](clockid_t c) {
    timespec ts{};
    clock_gettime(c, &ts);
    return static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
  };
  const Nanoseconds r0 = ns(CLOCK_REALTIME), m = ns(CLOCK_MONOTONIC), r1 = ns(CLOCK_REALTIME);
  return r0 + (r1 - r0) / 2 - m;
}

class StampClock {
 public:
  explicit StampClock(Nanoseconds realtime_offset_ns) noexcept : offset_(realtime_offset_ns) {}
  /// The stamp (CLOCK_REALTIME ns) of a sample whose mapped time is monotonic_ns; strictly increasing.
  [[nodiscard]] Nanoseconds stamp(Nanoseconds monotonic_ns) noexcept {
    Nanoseconds t = monotonic_ns + offset_;
    if (t <= last_) {
      t = last_ + 1;
      ++clamped_;
    }
    last_ = t;
    return t;
  }
  /// Stamps moved forward to keep the order.
  [[nodiscard]] std::uint64_t clamped() const noexcept { return clamped_; }

 private:
  Nanoseconds offset_;
  Nanoseconds last_ = std::numeric_limits<Nanoseconds>::min();
  std::uint64_t clamped_ = 0;
};

}  // namespace imurt::daemon
