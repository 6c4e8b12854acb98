// The calibrated model of one sensor triad and the float corrector:  a = T K (raw - b).
// T: misalignment (unit diagonal), K: diagonal scale, b: bias in raw units (docs/calibration.md).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "imurt/core/types.hpp"

namespace imurt::corrector {

struct TriadModel {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  ///< misalignment, unit diagonal
  Eigen::Vector3d K = Eigen::Vector3d::Ones();      ///< scale, physical units per raw unit
  Eigen::Vector3d b = Eigen::Vector3d::Zero();      ///< bias, raw units

  /// a = T K (raw - b)
  [[nodiscard]] Eigen::Vector3d apply(const Eigen::Vector3d& raw) const { return T * K.asDiagonal() * (raw - b); }
  /// raw = (T K)^-1 a + b
  [[nodiscard]] Eigen::Vector3d invert(const Eigen::Vector3d& a) const {
    return (T * K.asDiagonal()).inverse() * a + b;
  }
};

/// Calibration of an IMU: accelerometer and gyroscope models, in the units of the corrector's input
/// (m/s^2 and rad/s as decoded from the wire; identity by default).
struct ImuCalibration {
  TriadModel acc;
  TriadModel gyr;
};

/// Float corrector for the real-time loop: precomputed M = T K per triad, float math, no allocation.
/// On x86-64 (SSE2, the baseline) each triad is three broadcasts, three multiplies and two adds on 4-lane vectors
/// of M's columns; elsewhere the same arithmetic in scalar form. Both evaluate every output as
/// (M[r][0] x + M[r][1] y) + M[r][2] z with x = raw0 - b0 ..., in float, without fused multiply-add, so they give
/// bit-identical results (tested: correct_scalar() is the reference).
class FloatCorrector {
 public:
  FloatCorrector() = default;
  explicit FloatCorrector(const ImuCalibration& cal) noexcept { load(cal); }

  void load(const ImuCalibration& cal) noexcept {
    set(cal.acc, acc_);
    set(cal.gyr, gyr_);
  }

  /// Corrects acc and gyr of s in place and marks it corrected. Real-time safe.
  void operator()(ImuSample& s) const noexcept {
#if defined(__SSE2__)
    apply_sse(acc_, s.acc);
    apply_sse(gyr_, s.gyr);
    s.flags |= kFlagCorrected;
#else
    correct_scalar(s);
#endif
  }

  /// The scalar form of operator() (the reference the vector form is tested against).
  void correct_scalar(ImuSample& s) const noexcept {
    apply_scalar(acc_, s.acc);
    apply_scalar(gyr_, s.gyr);
    s.flags |= kFlagCorrected;
  }

 private:
  // M's columns padded to 4 lanes (lane 3 = 0) and the bias: col[c][r] = M(r, c).
  struct alignas(16) Triad {
    float col[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    float b[3] = {0, 0, 0};
  };

  static void set(const TriadModel& m, Triad& out) noexcept {
    const Eigen::Matrix3d tk = m.T * m.K.asDiagonal();
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) out.col[c][r] = static_cast<float>(tk(r, c));
      out.col[c][3] = 0;
      out.b[c] = static_cast<float>(m.b(c));
    }
  }
  static void apply_scalar(const Triad& t, std::array<float, 3>& v) noexcept {
    const float x = v[0] - t.b[0], y = v[1] - t.b[1], z = v[2] - t.b[2];
    v[0] = t.col[0][0] * x + t.col[1][0] * y + t.col[2][0] * z;
    v[1] = t.col[0][1] * x + t.col[1][1] * y + t.col[2][1] * z;
    v[2] = t.col[0][2] * x + t.col[1][2] * y + t.col[2][2] * z;
  }
#if defined(__SSE2__)
  static void apply_sse(const Triad& t, std::array<float, 3>& v) noexcept {
    // Scalar loads (each inside one of the 16-byte stores that copied the sample out of the ring: no
    // store-forwarding stall), vector arithmetic, then an 8-byte and a 4-byte store (never past v).
    const __m128 x = _mm_set1_ps(v[0] - t.b[0]);
    const __m128 y = _mm_set1_ps(v[1] - t.b[1]);
    const __m128 z = _mm_set1_ps(v[2] - t.b[2]);
    const __m128 r = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_load_ps(t.col[0]), x), _mm_mul_ps(_mm_load_ps(t.col[1]), y)),
                                _mm_mul_ps(_mm_load_ps(t.col[2]), z));
    _mm_storel_pi(reinterpret_cast<__m64*>(v.data()), r);
    _mm_store_ss(v.data() + 2, _mm_movehl_ps(r, r));
  }
#endif

  Triad acc_;
  Triad gyr_;
};

}  // namespace imurt::corrector
