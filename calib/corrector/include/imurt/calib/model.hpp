// The calibrated model of one sensor triad and the float corrector:  a = T K (raw - b).
// T: misalignment (unit diagonal), K: diagonal scale, b: bias in raw units (docs/calibration.md).
#pragma once

#include <Eigen/Core>
#include <string>

#include "imurt/types.hpp"

namespace imurt::calib {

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
class FloatCorrector {
 public:
  FloatCorrector() = default;
  explicit FloatCorrector(const ImuCalibration& cal) noexcept { load(cal); }

  void load(const ImuCalibration& cal) noexcept {
    set(cal.acc, acc_m_, acc_b_);
    set(cal.gyr, gyr_m_, gyr_b_);
  }

  /// Corrects acc and gyr of s in place and marks it corrected. Real-time safe.
  void operator()(ImuSample& s) const noexcept {
    apply(acc_m_, acc_b_, s.acc);
    apply(gyr_m_, gyr_b_, s.gyr);
    s.flags |= kFlagCorrected;
  }

 private:
  static void set(const TriadModel& m, float (&out_m)[9], float (&out_b)[3]) noexcept {
    const Eigen::Matrix3d tk = m.T * m.K.asDiagonal();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) out_m[3 * r + c] = static_cast<float>(tk(r, c));
      out_b[r] = static_cast<float>(m.b(r));
    }
  }
  static void apply(const float (&m)[9], const float (&b)[3], std::array<float, 3>& v) noexcept {
    const float x = v[0] - b[0], y = v[1] - b[1], z = v[2] - b[2];
    v[0] = m[0] * x + m[1] * y + m[2] * z;
    v[1] = m[3] * x + m[4] * y + m[5] * z;
    v[2] = m[6] * x + m[7] * y + m[8] * z;
  }

  float acc_m_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  float acc_b_[3] = {0, 0, 0};
  float gyr_m_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  float gyr_b_[3] = {0, 0, 0};
};

}  // namespace imurt::calib
