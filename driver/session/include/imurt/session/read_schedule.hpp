// imurt::session::ReadSchedule: the wake-up times of the driver thread in periodic-read mode
// (SessionConfig::read_period_ns > 0, docs/realtime.md "Periodic reads").
// Instead of waking for every frame, the driver thread sleeps until the next wake-up and reads everything that has
// arrived: one wake-up per period instead of one per frame (the wake-up, not the work, is what a sample costs on a
// virtualised host). Wake-ups are `period` apart on average, each moved by a pseudo-random offset in
// [-dither * period, +dither * period]: a fixed period would lock onto the frames' phase, so that the freshest frame
// of every read would have waited the same time in the kernel, and the clock mapping (the lower envelope of
// receipt - sensor time) would carry that wait as an offset of up to one frame period. With the dither some reads
// fall right after a frame arrived, and the envelope finds them.
// Thread context: one thread (the driver thread); no allocation, no syscalls.
#pragma once

#include <algorithm>
#include <cstdint>

#include "imurt/core/types.hpp"

namespace imurt::session {

class ReadSchedule {
 public:
  /// period_ns > 0; dither in [0, 0.5] (0: a fixed period, for comparison in tests).
  explicit ReadSchedule(Nanoseconds period_ns, double dither = 0.25,
                        std::uint64_t seed = 0x9E3779B97F4A7C15ULL) noexcept
      : period_(std::max<Nanoseconds>(period_ns, 1)),
        span_(static_cast<Nanoseconds>(std::clamp(dither, 0.0, 0.5) * static_cast<double>(period_))),
        state_(seed | 1) {}

  /// The wake-up after `now`: the nominal grid advances by one period per call (restarting at `now` when it fell
  /// more than a period behind, e.g. after a stall), plus this wake-up's dither; never before `now`.
  Nanoseconds next(Nanoseconds now) noexcept {
    base_ += period_;
    if (base_ < now - period_ || base_ > now + 2 * period_) base_ = now;
    return std::max(now, base_ + offset());
  }

  [[nodiscard]] Nanoseconds period_ns() const noexcept { return period_; }

 private:
  // Uniform in [-span_, +span_] from a xorshift64* generator.
  Nanoseconds offset() noexcept {
    if (span_ == 0) return 0;
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    const std::uint64_t r = state_ * 0x2545F4914F6CDD1DULL;
    return static_cast<Nanoseconds>(r % static_cast<std::uint64_t>(2 * span_ + 1)) - span_;
  }

  Nanoseconds period_;
  Nanoseconds span_;
  std::uint64_t state_;
  Nanoseconds base_ = 0;
};

}  // namespace imurt::session
