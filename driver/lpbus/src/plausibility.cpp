// Plausibility checks of data frames; see plausibility.hpp and docs/reliability.md ("False frames").
#include "imurt/lpbus/plausibility.hpp"

#include <algorithm>
#include <cstdlib>

namespace imurt::lpbus {

namespace {
constexpr std::int64_t kMaxGapTicks = 1'800'000;  // 1 h, as TickUnwrapper's forward limit
constexpr std::uint32_t kMissesBeforeNoPeriod = 16;

}  // namespace

void StreamCheck::set_rate(std::uint32_t rate_hz) noexcept {
  // Rates above 1 GHz are not rates; 0 means unknown.
  period_ns_ = rate_hz > 0 && rate_hz <= 1'000'000'000u ? 1'000'000'000LL / rate_hz : 0;
  trust_period_ = true;
}

void StreamCheck::reset() noexcept {
  locked_ = false;
  held_ = false;
  kept_ = false;
  misses_in_row_ = 0;
  trust_period_ = true;
}

bool StreamCheck::continues(const Ref& from, const Ref& to) const noexcept {
  if (from.id != to.id) return false;
  const std::int64_t d = static_cast<std::int32_t>(to.ticks - from.ticks);
  if (d < 0 || d > kMaxGapTicks) return false;
  if (d == 0) return period_ns_ == 0 || period_ns_ < kTickNs;
  const Nanoseconds dt = d * kTickNs;
  if (!period_required() || d > kOneSecondTicks) return true;  // long gaps: the sensor's rate error adds up
  // A whole number m >= 1 of periods, within one count (the count is the sample time rounded down to 2 ms).
  const std::int64_t m = std::max<std::int64_t>(1, (dt + period_ns_ / 2) / period_ns_);
  return std::llabs(dt - m * period_ns_) < kTickNs;
}

StreamCheck::Decision StreamCheck::judge_against_last(const Ref& x) noexcept {
  Decision d;
  if (locked_ && on_time(last_, x)) {
    last_ = x;
    misses_in_row_ = 0;
    d.deliver = true;
  } else {
    cand_ = x;
    held_ = true;
    kept_ = false;
    d.hold = true;
    // Not one frame on time for this long: the configured rate is not the stream's (the device runs at another
    // rate, a multiple or not): keep only forward steps rather than hold (or drop) every frame.
    if (++misses_in_row_ >= kMissesBeforeNoPeriod) trust_period_ = false;
  }
  return d;
}

StreamCheck::Decision StreamCheck::update_slow(const Ref& x) noexcept {
  if (!held_) return judge_against_last(x);
  held_ = false;
  const Ref c = cand_;
  // The held frame is a sample when this one goes on from it, and it either went on from the last accepted frame
  // too (a gap) or this one does not (a reset: the stream now goes on from the held frame).
  if (continues(c, x) && (!locked_ || continues(last_, c) || !continues(last_, x))) {
    last_ = c;
    locked_ = true;
    Decision d = judge_against_last(x);
    d.release_held = true;
    return d;
  }
  // A gap frame and then a frame that goes on from neither it nor the stream: this one is the outlier.
  if (locked_ && !kept_ && continues(last_, c) && !continues(c, x) && !continues(last_, x)) {
    held_ = true;
    kept_ = true;
    Decision d;
    d.drop = true;
    return d;
  }
  Decision d = judge_against_last(x);
  d.drop_held = true;
  return d;
}

bool StreamCheck::finish() noexcept {
  const bool deliver = held_ && locked_ && continues(last_, cand_);
  reset();
  return deliver;
}

}  // namespace imurt::lpbus
