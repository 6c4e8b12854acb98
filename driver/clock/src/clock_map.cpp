// Lower-envelope clock mapping; see clock_map.hpp for the model and docs/driver.md for the measured error.
#include "imurt/clock/clock_map.hpp"

#include "imurt/clock/gaps.hpp"

#include <algorithm>
#include <cmath>

namespace imurt::clock {

namespace {
// A forward sensor jump this much larger than the host time that passed is a re-set clock, not a gap.
constexpr Nanoseconds kJumpSlack = 2'000'000'000;
// Shortest mapped step while a drop of the estimate is slewed in: 3/4 of the sensor step.
constexpr std::int64_t kMinStepNum = 3, kMinStepDen = 4;
}  // namespace

ClockMapper::ClockMapper(const ClockMapperConfig& cfg) noexcept : cfg_(cfg) {
  cfg_.buckets = std::clamp(cfg_.buckets, 2, kMaxBuckets);
  if (cfg_.bucket_ns <= 0) cfg_.bucket_ns = 1'000'000'000;
  if (cfg_.tick_ns <= 0) cfg_.tick_ns = 2'000'000;
}

void ClockMapper::set_stream_rate(std::uint32_t hz) noexcept {
  cfg_.stream_rate_hz = hz;
  step_ticks_learned_ = 0;
}

void ClockMapper::reset_mapping_keep_clock() noexcept {
  count_ = 0;
  head_ = 0;
  icpt_ = slope_ = 0;
  step_ticks_learned_ = 0;
}

void ClockMapper::reset() noexcept {
  reset_mapping_keep_clock();
  have_ = false;
  last_out_ = last_host_ = 0;
}

std::uint32_t ClockMapper::detect_missing(std::int64_t dticks) noexcept {
  if (dticks <= 0) return 0;
  const Nanoseconds kTick = cfg_.tick_ns;
  const Nanoseconds d = dticks * kTick;
  if (cfg_.stream_rate_hz == 0) {
    // Unknown rate: the smallest step seen is the sample period.
    if (step_ticks_learned_ == 0 || dticks < step_ticks_learned_) step_ticks_learned_ = dticks;
    const auto n = (dticks + step_ticks_learned_ / 2) / step_ticks_learned_;
    return n > 1 ? static_cast<std::uint32_t>(n - 1) : 0;
  }
  const Nanoseconds period = 1'000'000'000LL / cfg_.stream_rate_hz;
  const std::uint64_t n = missing_before(d, period, kTick);
  return static_cast<std::uint32_t>(std::min<std::uint64_t>(n, 0xFFFFFFFFu));
}

void ClockMapper::refit() noexcept {
  // Least squares through the bucket minima. The newest bucket is still filling (its minimum is biased upwards:
  // right after it opened it may hold one sample, which with periodic reads can have waited a whole read period)
  // so it is left out once one complete bucket exists; with one complete bucket the line is flat through its minimum.
  const int use = count_ >= 2 ? count_ - 1 : count_;
  double st = 0, so = 0, stt = 0, sto = 0;
  for (int i = 0; i < use; ++i) {
    const int k = (head_ - (count_ - 1 - i) + kMaxBuckets) % kMaxBuckets;  // oldest first; last one skipped
    st += ring_[k].t;
    so += ring_[k].off;
  }
  const double mt = st / use, mo = so / use;
  for (int i = 0; i < use; ++i) {
    const int k = (head_ - (count_ - 1 - i) + kMaxBuckets) % kMaxBuckets;
    const double dt = ring_[k].t - mt;
    stt += dt * dt;
    sto += dt * (ring_[k].off - mo);
  }
  slope_ = (use >= 2 && stt > 0) ? sto / stt : 0.0;
  icpt_ = mo - slope_ * mt;
}

MappedTime ClockMapper::map(std::int64_t sensor_ticks, bool sensor_reset, Nanoseconds host_time_ns) noexcept {
  MappedTime out;
  const Nanoseconds kTick = cfg_.tick_ns;
  const std::int64_t ticks = sensor_ticks;  // after a reset the count continues at +1: the offset line restarts below
  bool reset = sensor_reset;
  const bool host = host_time_ns > 0;
  if (have_ && !reset && host) {
    const Nanoseconds host_dt = host_time_ns - last_host_;
    if ((ticks - last_ticks_) * kTick > host_dt + kJumpSlack) reset = true;  // clock re-set forwards
  }
  if (reset) {
    ++resets_;
    out.reset = true;
    // Across a reset the sensor clock says nothing: estimate what went missing from the host clock.
    if (host && cfg_.stream_rate_hz > 0 && have_) {
      const Nanoseconds period = 1'000'000'000LL / cfg_.stream_rate_hz;
      const std::int64_t n = (host_time_ns - last_host_ + period / 2) / period;
      out.missing = n > 1 ? static_cast<std::uint32_t>(std::min<std::int64_t>(n - 1, UINT32_MAX)) : 0;
    }
    reset_mapping_keep_clock();  // keeps last_out_: mapped times stay increasing across the reset
  } else if (have_) {
    out.missing = detect_missing(ticks - last_ticks_);
  }
  if (out.missing > 0) {
    out.gap = true;
    ++gaps_;
    missing_total_ += out.missing;
  }
  last_ticks_ = ticks;
  const Nanoseconds sensor_ns = ticks * kTick;

  if (!host) {
    have_ = true;
    out.sensor_time_ns = sensor_ns;
    last_out_ = last_sensor_ns_ = sensor_ns;
    return out;
  }
  last_host_ = host_time_ns;

  if (count_ == 0) {
    origin_ = sensor_ns;
    off0_ = static_cast<double>(host_time_ns - sensor_ns);
  }
  const double t = static_cast<double>(sensor_ns - origin_);
  const double off = static_cast<double>(host_time_ns - sensor_ns) - off0_;
  const std::int64_t index = (sensor_ns - origin_) / cfg_.bucket_ns;
  if (count_ == 0 || index != ring_[head_].index) {
    if (count_ > 0) head_ = (head_ + 1) % kMaxBuckets;
    ring_[head_] = Bucket{index, t, off};
    count_ = std::min(count_ + 1, cfg_.buckets);
    refit();
  } else if (off < ring_[head_].off) {
    ring_[head_].t = t;
    ring_[head_].off = off;
    refit();
  }
  double est = icpt_ + slope_ * t;
  if (off < est) est = off;  // a sample can not arrive before it was taken: the envelope is below every point
  last_offset_ = est + off0_;
  Nanoseconds mapped = sensor_ns + static_cast<Nanoseconds>(std::llround(last_offset_));
  if (mapped > host_time_ns) mapped = host_time_ns;
  if (have_) {
    // The envelope only learns that earlier samples arrived late when a faster one comes: the estimate then drops
    // and the line would step back. Stamps already given out cannot move, so the drop is slewed in: each step is
    // at least 3/4 of the sensor step (never the 1 ns of a bare forced increase). Across a reset the
    // sensor step means nothing; the host clock moved on, so the mapped time does too.
    const std::int64_t dsensor = reset ? 0 : sensor_ns - last_sensor_ns_;
    // divided first: a sensor step of centuries (a corrupt log) must not overflow (found by fuzz_candump)
    const Nanoseconds min_step = std::max<Nanoseconds>(
        1, dsensor / kMinStepDen * kMinStepNum + dsensor % kMinStepDen * kMinStepNum / kMinStepDen);
    if (mapped < last_out_ + min_step) mapped = last_out_ + min_step;
  }
  last_sensor_ns_ = sensor_ns;
  last_out_ = mapped;
  have_ = true;
  out.sensor_time_ns = mapped;
  return out;
}

}  // namespace imurt::clock
