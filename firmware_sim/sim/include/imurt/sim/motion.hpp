// Motion profiles: true attitude, angular rate and specific force of the IMU at time t.
// Frames: world z up; attitude q rotates sensor-frame vectors into the world (v_w = q v_s). The IMU rotates about its
// own centre and Earth rotation is ignored, so specific force f_s = q^-1 (0, 0, +g) and omega_s is the body rate.
// Every segment rotates about one fixed sensor-frame axis u with angle phi(t): q(t) = q0 * AngleAxis(phi(t), u),
// so omega_s = u * phi'(t) exactly; integrating the reported omega reproduces the attitude.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "imurt/sim/config.hpp"

namespace imurt::sim {

/// What the IMU truly experiences at one instant.
struct TrueMotion {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< sensor -> world
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();          ///< true specific force, m/s^2, sensor frame
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();          ///< true angular rate, rad/s, sensor frame
  int pose = 0;           ///< index of the current segment's pose (static holds and the moves into them share it)
  bool is_static = true;  ///< the IMU is held still (angular rate exactly zero)
};

/// One piece of a profile.
struct Segment {
  enum class Kind : std::uint8_t {
    kHold,      ///< still at q0
    kMove,      ///< rotate by angle about u, raised-cosine speed: phi'(tau) = angle/D (1 - cos 2 pi tau)
    kSpinUp,    ///< rate rises 0 -> rate with a raised cosine over D
    kSpin,      ///< constant rate about u
    kSpinDown,  ///< rate falls rate -> 0 with a raised cosine over D
  };
  Kind kind = Kind::kHold;
  double t0 = 0;        ///< start time, s
  double duration = 0;  ///< s
  Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, sensor frame (of q0)
  double angle = 0;                                 ///< kMove: total angle, rad
  double rate = 0;                                  ///< kSpin*: plateau rate, rad/s (signed)
  int pose = 0;

  /// Angle phi and rate phi' at local time s in [0, duration].
  void angle_rate(double s, double& phi, double& phidot) const noexcept;
  /// Attitude at the end of the segment.
  [[nodiscard]] Eigen::Quaterniond q_end() const noexcept;
};

/// A profile: consecutive segments. After the last one the final attitude is held.
class MotionProfile {
 public:
  /// Builds the profile of cfg.profile; random attitudes/durations of multi-pose come from seed.
  MotionProfile(const ProfileConfig& cfg, double gravity, std::uint64_t seed);

  /// Motion at time t (s, >= 0). Fast when t increases monotonically (cursor), correct for any t.
  void at(double t, TrueMotion& out) const noexcept;

  /// Natural length of the profile, s (static: 60 s).
  [[nodiscard]] double duration() const noexcept { return duration_; }
  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segs_; }
  [[nodiscard]] double gravity() const noexcept { return g_; }

 private:
  void add(Segment s);
  void add_hold(double d, int pose);
  void add_move_to(const Eigen::Quaterniond& target, double d, int pose);
  std::vector<Segment> segs_;
  double duration_ = 0;
  double g_;
  mutable std::size_t cursor_ = 0;
};

}  // namespace imurt::sim
