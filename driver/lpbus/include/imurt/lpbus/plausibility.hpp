// Plausibility of IMU data frames beyond the 16-bit checksum (docs/reliability.md, "False frames").
// LPBUS's LRC is a plain byte sum: two bit flips of the same weight in opposite directions cancel, so about 1 in 16
// frames with two flips passes it. Such a frame decodes (its length and command were right) but its sensor id, its
// timestamp or its values are wrong. The checks here decide, with what the stream already showed, whether a data
// frame that passed the parser, the size check (decode_data) and the finite check is a sample. Used alike by the
// live session (driver/session) and the capture reader (calib/readers), so live and replay agree.
// Pure code: no allocation, no exceptions, no clock; a few integer operations per frame. One per stream, one thread.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"

namespace imurt::lpbus {

/// Largest |acc| and |gyro| a sample may carry: 4x the IG1's widest ranges (16 g, 2000 deg/s). A float32 frame
/// whose exponent bits were flipped (1e20 m/s^2) is not a measurement. 16-bit values are bounded by their counts
/// and not range-checked (a gyro scale the sources disagree on, 100 or 1000, must not reject real frames).
inline constexpr float kMaxPlausibleAccMps2 = 64.f * 9.80665f;
inline constexpr float kMaxPlausibleGyrRadps = 8000.f * 0.017453292519943295f;

/// True when the sample's acc and gyro (SI, as to_sample fills them) are within the bounds above, or the format is
/// 16-bit. NaN is not in range. Inline: it is on every frame's path.
inline bool values_in_range(const ImuSample& s, const DataFormat& fmt) noexcept {
  if (!fmt.precision32) return true;
  // Written so that NaN fails too.
  const auto in = [](const std::array<float, 3>& v, float bound) noexcept {
    return std::fabs(v[0]) <= bound && std::fabs(v[1]) <= bound && std::fabs(v[2]) <= bound;
  };
  if ((s.flags & kFlagAcc) != 0 && !in(s.acc, kMaxPlausibleAccMps2)) return false;
  if ((s.flags & kFlagGyr) != 0 && !in(s.gyr, kMaxPlausibleGyrRadps)) return false;
  return true;
}

/// Continuity of the sensor id and the timestamp across a stream of data frames.
///
/// A frame whose id and step from the last accepted frame are "on time" (one period, within one 2 ms count) is a
/// sample at once: in normal operation that is every frame, so the checks add no latency. Any other frame (after a
/// gap, a sensor reset, a wrap is on time) is held until the next frame decides:
///   - the next frame continues from the held one (same id, a forward step that is a whole number of periods, or
///     any forward step over 1 s, up to 1 h), and either the held frame continued from the last accepted one too
///     (a real gap) or the next frame does not (a sensor reset, a timestamp set, a new device): the held frame is a
///     sample (delivered then, one period late, before the next);
///   - the held frame continued from the last accepted one (a gap) and the next frame continues from neither: the
///     next frame is the outlier (a corrupted frame right after a gap: the corruption that made the gap often makes
///     the false frame too). It is dropped and the held frame waits for the frame after it, once; after that
///     the rule below applies (a gap then a sensor reset loses the frame before the reset and the reset's first);
///   - otherwise the held frame is implausible and dropped (a corrupted timestamp or id: the stream goes on from the
///     last accepted frame).
/// The first frame of a stream is held the same way (two consecutive frames lock the stream). A frame held when the
/// stream ends is delivered if it continued from the last accepted one (finish()). After 16 frames in a row that were
/// not on time (a wrong configured rate: held and then dropped, or held and released one period late) the period is
/// no longer required, only forward steps: a misconfiguration loses at most 16 frames, never the stream.
/// Steps are modulo 2^32 (the wrap is a normal step).
class StreamCheck {
 public:
  /// rate_hz: the configured stream rate (0: unknown, any forward step up to 1 s is on time).
  explicit StreamCheck(std::uint32_t rate_hz = 0) noexcept { set_rate(rate_hz); }

  /// What to do with the held frame and with this one. At most one of release_held / drop_held; exactly one of
  /// deliver / hold / drop. When release_held, the held frame goes first. drop comes alone (the held frame stays).
  struct Decision {
    bool release_held = false;  ///< the held frame is a sample: deliver it now
    bool drop_held = false;     ///< the held frame was implausible: drop it (count it)
    bool deliver = false;       ///< this frame is a sample: deliver it now
    bool hold = false;          ///< keep this frame until the next one decides (replacing none: see above)
    bool drop = false;          ///< this frame is implausible: drop it (count it); the held frame stays held
  };
  /// Inline: the on-time frame of a locked stream (every frame in normal operation) costs a few compares here; the
  /// rest is out of line.
  Decision update(std::uint16_t sensor_id, std::uint32_t ticks) noexcept {
    const Ref x{sensor_id, ticks};
    if (!held_ && locked_ && on_time(last_, x)) {
      last_ = x;
      misses_in_row_ = 0;
      Decision d;
      d.deliver = true;
      return d;
    }
    return update_slow(x);
  }

  /// End of the stream (hang-up, end of a capture): true when the held frame is to be delivered, false when it is to
  /// be dropped (or nothing is held). Then the stream starts over.
  bool finish() noexcept;
  /// A new stream (reconnect): forgets everything; a held frame is dropped without a verdict.
  void reset() noexcept;
  void set_rate(std::uint32_t rate_hz) noexcept;

  [[nodiscard]] bool holding() const noexcept { return held_; }
  [[nodiscard]] bool locked() const noexcept { return locked_; }
  [[nodiscard]] bool period_required() const noexcept { return period_ns_ > 0 && trust_period_; }

 private:
  struct Ref {
    std::uint16_t id = 0;
    std::uint32_t ticks = 0;
  };
  static constexpr std::int64_t kOneSecondTicks = 1'000'000'000 / kTickNs;  // 500

  // One period from `from`, within one count (the count is the sample time rounded down to 2 ms); any forward step
  // up to 1 s when the period is unknown or no longer required. The same id.
  [[nodiscard]] bool on_time(const Ref& from, const Ref& to) const noexcept {
    if (from.id != to.id) return false;
    const std::int64_t d = static_cast<std::int32_t>(to.ticks - from.ticks);  // modulo 2^32: the wrap is a step
    if (d < 0) return false;
    if (d == 0) return period_ns_ == 0 || period_ns_ < kTickNs;  // two samples in one count: above 500 Hz only
    if (!period_required()) return d <= kOneSecondTicks;
    const Nanoseconds e = d * kTickNs - period_ns_;
    return e > -kTickNs && e < kTickNs;
  }
  [[nodiscard]] bool continues(const Ref& from, const Ref& to) const noexcept;
  Decision judge_against_last(const Ref& x) noexcept;
  Decision update_slow(const Ref& x) noexcept;

  Nanoseconds period_ns_ = 0;
  bool trust_period_ = true;
  bool locked_ = false;
  bool held_ = false;
  bool kept_ = false;                // the held frame already outlived one outlier after it
  Ref last_{};                       // last accepted frame
  Ref cand_{};                       // the held frame
  std::uint32_t misses_in_row_ = 0;  // frames in a row not on time (held)
};

}  // namespace imurt::lpbus
