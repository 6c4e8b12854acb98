// Fixed-point corrector for 16-bit wire counts: a = T K (raw - b) in integer arithmetic, bit exact on every run.
//
// Input: ImuSample::acc_counts / gyr_counts (int16 wire values, present when kFlagRawCounts). Output per axis: int32
// in a fixed LSB (kFixedAccLsb = 1e-5 m/s^2, kFixedGyrLsb = 1e-6 rad/s), written back into ImuSample::acc/gyr as
// float SI (out * LSB) with kFlagCorrected | kFlagFixedPoint. Samples without counts (32-bit float mode) go through
// the float path (FloatCorrector) and do not get kFlagFixedPoint.
//
// Arithmetic (per triad, q = SI per input count, L = output LSB):
//   Mq = T K q / L                   (output LSB per input count, real)
//   bc = b / q                       (bias in input counts, real)
//   Mi = round(Mq 2^F)               (int64, Q.F), F = kFrac = 24
//   Oi = round(2^F sum_j Mq_ij bc_j) (int64, Q.F): the bias folded in after the multiply, so bias precision does
//                                    not depend on a second Q format
//   out_i = sat32( (sum_j Mi_ij c_j - Oi + 2^(F-1)) >> F )   round to nearest (half up), arithmetic shift
// No-overflow bound (enforced by check(): |Mq_ij| <= 2^15 - 1, |bc_j| <= 2^16; and |c_j| <= 2^15 for int16):
//   |Mi_ij| <= (2^15 - 1) 2^F + 1/2 < 2^(15+F);  |sum_j Mi_ij c_j| < 3 2^(30+F);
//   |Oi| <= 3 (2^15 - 1) 2^16 2^F + 1/2 < 3 2^(31+F);  total < 9 2^(30+F) + 2^(F-1) < 2^(34+F) = 2^58 < 2^63.
// Error vs exact sum_j Mq_ij (c_j - bc_j): |Mi/2^F - Mq| <= 2^-(F+1) gives <= 3 2^15 2^-(F+1) = 0.003 LSB, Oi
// rounding <= 2^-(F+1), final rounding <= 0.5 LSB: total <= 0.503 LSB. Truncation would bias the mean by -0.5 LSB.
// Thread context: construct/load off the real-time path; operator() is real-time safe (no allocation, locks,
// exceptions or logging), const and reentrant.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"
#include "imurt/corrector/model.hpp"

namespace imurt::corrector {

inline constexpr double kFixedAccLsb = 1e-5;  ///< m/s^2 per output count of the fixed-point corrector
inline constexpr double kFixedGyrLsb = 1e-6;  ///< rad/s per output count of the fixed-point corrector

/// SI value of one int16 wire count: acc 1000 counts per g (m/s^2 via kStandardGravity); gyro per lpbus::scale16
/// (10 counts per deg/s, or 100/1000 per rad/s in radians mode: the caller passes scale16 and the unit).
struct WireScales {
  double acc_si_per_count = kStandardGravity / 1000.0;  ///< m/s^2 per count
  double gyr_si_per_count = kDegToRad / 10.0;           ///< rad/s per count

  /// From the codec's 16-bit scales (value = int16 / scale): acc_scale16 in counts per g, gyr_scale16 in counts per
  /// deg/s (gyr_radians false) or per rad/s (true). E.g. lpbus(lpbus::scale16(kAccRaw, fmt),
  /// lpbus::scale16(kGyrIRaw, fmt), fmt.radians).
  static WireScales lpbus(double acc_scale16, double gyr_scale16, bool gyr_radians) noexcept {
    WireScales w;
    w.acc_si_per_count = kStandardGravity / acc_scale16;
    w.gyr_si_per_count = (gyr_radians ? 1.0 : kDegToRad) / gyr_scale16;
    return w;
  }
};

class FixedCorrector {
 public:
  static constexpr int kFrac = 24;                   ///< F: fractional bits of Mi and Oi
  static constexpr double kMaxCoeff = 32767.0;       ///< |Mq_ij| bound, output LSB per count
  static constexpr double kMaxBiasCounts = 65536.0;  ///< |bc_j| bound, input counts
  static constexpr std::int64_t kHalf = std::int64_t{1} << (kFrac - 1);
  static_assert(34 + kFrac < 63, "the accumulation bound 2^(34+F) must stay below 2^63");

  /// Identity calibration with the default wire scales.
  FixedCorrector() noexcept { load(ImuCalibration{}, WireScales{}); }
  /// cal is in the SI input units of the float path (m/s^2 and rad/s as decoded from the wire).
  FixedCorrector(const ImuCalibration& cal, const WireScales& scales) noexcept { load(cal, scales); }

  /// Checks that cal fits the fixed-point bounds with these scales; the error names triad and element. Control path
  /// (a calibration being loaded), never per sample: it allocates its message.
  [[nodiscard]] static Status check(const ImuCalibration& cal, const WireScales& scales) {
    if (Status s = check_triad(cal.acc, scales.acc_si_per_count, kFixedAccLsb, "accelerometer"); !s) return s;
    return check_triad(cal.gyr, scales.gyr_si_per_count, kFixedGyrLsb, "gyroscope");
  }

  /// Loads a calibration. If it violates the bounds (see check()), valid() is false and every sample takes the
  /// float path, so the output is still correct, just not fixed point.
  void load(const ImuCalibration& cal, const WireScales& scales) noexcept {
    float_.load(cal);
    valid_ =
        fits(cal.acc, scales.acc_si_per_count, kFixedAccLsb) && fits(cal.gyr, scales.gyr_si_per_count, kFixedGyrLsb);
    if (!valid_) return;
    set(cal.acc, scales.acc_si_per_count, kFixedAccLsb, acc_);
    set(cal.gyr, scales.gyr_si_per_count, kFixedGyrLsb, gyr_);
  }
  [[nodiscard]] bool valid() const noexcept { return valid_; }

  /// Corrects s in place. Real-time safe.
  void operator()(ImuSample& s) const noexcept {
    if (!valid_ || (s.flags & kFlagRawCounts) == 0) {
      float_(s);
      return;
    }
    std::array<std::int32_t, 3> a, g;
    apply(acc_, s.acc_counts, a);
    apply(gyr_, s.gyr_counts, g);
    for (int i = 0; i < 3; ++i) {
      s.acc[static_cast<std::size_t>(i)] =
          static_cast<float>(static_cast<double>(a[static_cast<std::size_t>(i)]) * kFixedAccLsb);
      s.gyr[static_cast<std::size_t>(i)] =
          static_cast<float>(static_cast<double>(g[static_cast<std::size_t>(i)]) * kFixedGyrLsb);
    }
    s.flags |= kFlagCorrected | kFlagFixedPoint;
  }

  /// The integer outputs: accelerometer in kFixedAccLsb, gyroscope in kFixedGyrLsb. Requires valid().
  void correct_acc(const std::array<std::int16_t, 3>& counts, std::array<std::int32_t, 3>& out) const noexcept {
    apply(acc_, counts, out);
  }
  void correct_gyr(const std::array<std::int16_t, 3>& counts, std::array<std::int32_t, 3>& out) const noexcept {
    apply(gyr_, counts, out);
  }

  /// Q.F coefficients, exposed for tests of the bound.
  struct Triad {
    std::int64_t m[9] = {};  ///< Mi, row major
    std::int64_t o[3] = {};  ///< Oi
  };
  [[nodiscard]] const Triad& acc_coefficients() const noexcept { return acc_; }
  [[nodiscard]] const Triad& gyr_coefficients() const noexcept { return gyr_; }

 private:
  static bool fits(const TriadModel& m, double q, double lsb) noexcept {
    const Eigen::Matrix3d mq = m.T * m.K.asDiagonal() * (q / lsb);
    const Eigen::Vector3d bc = m.b / q;
    if (!mq.allFinite() || !bc.allFinite()) return false;
    return mq.cwiseAbs().maxCoeff() <= kMaxCoeff && bc.cwiseAbs().maxCoeff() <= kMaxBiasCounts;
  }
  static Status check_triad(const TriadModel& m, double q, double lsb, const char* name) {
    const Eigen::Matrix3d mq = m.T * m.K.asDiagonal() * (q / lsb);
    const Eigen::Vector3d bc = m.b / q;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        if (!(std::abs(mq(r, c)) <= kMaxCoeff))
          return fail(std::string(name) + ": (T K)[" + std::to_string(r) + "][" + std::to_string(c) +
                      "] = " + std::to_string(mq(r, c)) + " output LSB per count exceeds the fixed-point bound " +
                      std::to_string(kMaxCoeff));
      if (!(std::abs(bc(r)) <= kMaxBiasCounts))
        return fail(std::string(name) + ": b[" + std::to_string(r) + "] = " + std::to_string(bc(r)) +
                    " counts exceeds the fixed-point bound " + std::to_string(kMaxBiasCounts));
    }
    return {};
  }
  static void set(const TriadModel& m, double q, double lsb, Triad& t) noexcept {
    const Eigen::Matrix3d mq = m.T * m.K.asDiagonal() * (q / lsb);
    const Eigen::Vector3d bc = m.b / q;
    const long double scale = std::ldexp(1.0L, kFrac);
    for (int r = 0; r < 3; ++r) {
      long double o = 0;
      for (int c = 0; c < 3; ++c) {
        t.m[3 * r + c] = std::llround(static_cast<long double>(mq(r, c)) * scale);
        o += static_cast<long double>(mq(r, c)) * static_cast<long double>(bc(c));
      }
      t.o[r] = std::llround(o * scale);
    }
  }
  static std::int32_t sat32(std::int64_t v) noexcept {
    constexpr std::int64_t lo = std::numeric_limits<std::int32_t>::min();
    constexpr std::int64_t hi = std::numeric_limits<std::int32_t>::max();
    return static_cast<std::int32_t>(v < lo ? lo : (v > hi ? hi : v));
  }
  static void apply(const Triad& t, const std::array<std::int16_t, 3>& c, std::array<std::int32_t, 3>& out) noexcept {
    const std::int64_t x = c[0], y = c[1], z = c[2];
    for (std::size_t r = 0; r < 3; ++r) {
      const std::int64_t acc = t.m[3 * r] * x + t.m[3 * r + 1] * y + t.m[3 * r + 2] * z - t.o[r];
      out[r] = sat32((acc + kHalf) >> kFrac);  // C++20: >> is arithmetic
    }
  }

  Triad acc_, gyr_;
  bool valid_ = false;
  FloatCorrector float_;
};

}  // namespace imurt::corrector
