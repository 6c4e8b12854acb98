#include "imurt/sim/motion.hpp"

#include <cmath>

#include "imurt/sim/random.hpp"

namespace imurt::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586476925;
constexpr double kPiD = 3.141592653589793238463;
}  // namespace

void Segment::angle_rate(double s, double& phi, double& phidot) const noexcept {
  const double D = duration;
  switch (kind) {
    case Kind::kHold:
      phi = 0;
      phidot = 0;
      return;
    case Kind::kMove: {
      // phi(tau) = angle (tau - sin(2 pi tau) / (2 pi)): rate and acceleration zero at both ends.
      const double tau = s / D;
      phi = angle * (tau - std::sin(kTwoPi * tau) / kTwoPi);
      phidot = angle / D * (1.0 - std::cos(kTwoPi * tau));
      return;
    }
    case Kind::kSpinUp:
      phidot = rate * 0.5 * (1.0 - std::cos(kPiD * s / D));
      phi = rate * 0.5 * (s - D / kPiD * std::sin(kPiD * s / D));
      return;
    case Kind::kSpin:
      phi = rate * s;
      phidot = rate;
      return;
    case Kind::kSpinDown:
      phidot = rate * 0.5 * (1.0 + std::cos(kPiD * s / D));
      phi = rate * 0.5 * (s + D / kPiD * std::sin(kPiD * s / D));
      return;
  }
  phi = phidot = 0;
}

Eigen::Quaterniond Segment::q_end() const noexcept {
  double phi = 0, phidot = 0;
  angle_rate(duration, phi, phidot);
  return (q0 * Eigen::Quaterniond(Eigen::AngleAxisd(phi, axis))).normalized();
}

void MotionProfile::add(Segment s) {
  s.t0 = duration_;
  duration_ += s.duration;
  segs_.push_back(s);
}

void MotionProfile::add_hold(double d, int pose) {
  Segment s;
  s.kind = Segment::Kind::kHold;
  s.duration = d;
  s.q0 = segs_.empty() ? Eigen::Quaterniond::Identity() : segs_.back().q_end();
  s.pose = pose;
  add(s);
}

void MotionProfile::add_move_to(const Eigen::Quaterniond& target, double d, int pose) {
  Segment s;
  s.kind = Segment::Kind::kMove;
  s.duration = d;
  s.q0 = segs_.empty() ? Eigen::Quaterniond::Identity() : segs_.back().q_end();
  // Relative rotation in the sensor frame of q0, shortest way round.
  Eigen::Quaterniond rel = s.q0.conjugate() * target;
  if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
  const Eigen::AngleAxisd aa(rel.normalized());
  s.angle = aa.angle();
  s.axis = s.angle > 1e-12 ? aa.axis() : Eigen::Vector3d::UnitZ();
  s.pose = pose;
  add(s);
}

MotionProfile::MotionProfile(const ProfileConfig& cfg, double gravity, std::uint64_t seed) : g_(gravity) {
  using Q = Eigen::Quaterniond;
  switch (cfg.type) {
    case ProfileType::kStatic:
      add_hold(60.0, 0);
      break;
    case ProfileType::kSixFace: {
      // Faces in order +x up, -x up, +y up, -y up, +z up, -z up; the device starts lying on the first face.
      const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d axes[6] = {Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                       -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
      // face_cycles > 1 repeats the sequence (the last face rotates back to the first), numbering poses on.
      for (int i = 0; i < 6 * std::max(1, cfg.face_cycles); ++i) {
        const int f = i % 6;
        Q qf;
        if (axes[f].dot(up) < -0.5)
          qf = Q(Eigen::AngleAxisd(kPiD, Eigen::Vector3d::UnitX()));
        else
          qf = Q::FromTwoVectors(axes[f], up);
        if (i == 0) {
          Segment s;
          s.kind = Segment::Kind::kHold;
          s.duration = cfg.face_hold_s;
          s.q0 = qf;
          s.pose = 0;
          add(s);
        } else {
          add_move_to(qf, cfg.rotation_s, i);
          add_hold(cfg.face_hold_s, i);
        }
      }
      break;
    }
    case ProfileType::kMultiPose: {
      Rng rng(derive_seed(seed, 0x6d6f74696f6eull));  // "motion": independent of the noise stream
      add_hold(cfg.initial_static_s, 0);
      for (int i = 1; i <= cfg.poses; ++i) {
        // Uniform random attitude (Shoemake), reached by a smooth rotation, then held still.
        const double u1 = rng.uniform(), u2 = rng.uniform() * kTwoPi, u3 = rng.uniform() * kTwoPi;
        const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
        const Q target(a * std::cos(u2), b * std::sin(u3), b * std::cos(u3), a * std::sin(u2));
        const double move = cfg.move_min_s + (cfg.move_max_s - cfg.move_min_s) * rng.uniform();
        const double hold = cfg.hold_min_s + (cfg.hold_max_s - cfg.hold_min_s) * rng.uniform();
        add_move_to(target.normalized(), move, i);
        add_hold(hold, i);
      }
      break;
    }
    case ProfileType::kTurntable: {
      // For each axis: turn it up, rest, spin +rate, rest, spin -rate, rest. Gravity stays on the spin axis.
      const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
      int pose = 0;
      for (int ax = 0; ax < 3; ++ax) {
        const Q qup = Q::FromTwoVectors(axes[ax], Eigen::Vector3d::UnitZ());
        if (ax == 0) {
          Segment s;
          s.kind = Segment::Kind::kHold;
          s.duration = cfg.initial_static_s > 0 ? cfg.initial_static_s : cfg.rest_s;
          s.q0 = qup;
          s.pose = pose;
          add(s);
        } else {
          add_move_to(qup, cfg.rotation_s, ++pose);
          add_hold(cfg.rest_s, pose);
        }
        for (double sense : {1.0, -1.0}) {
          ++pose;
          const double rate = sense * cfg.turntable_rates(ax);
          for (auto kind : {Segment::Kind::kSpinUp, Segment::Kind::kSpin, Segment::Kind::kSpinDown}) {
            Segment s;
            s.kind = kind;
            s.duration = kind == Segment::Kind::kSpin ? cfg.spin_s : cfg.ramp_s;
            s.q0 = segs_.back().q_end();
            s.axis = axes[ax];
            s.rate = rate;
            s.pose = pose;
            add(s);
          }
          add_hold(cfg.rest_s, pose);
        }
      }
      break;
    }
  }
}

void MotionProfile::at(double t, TrueMotion& out) const noexcept {
  std::size_t i = cursor_ < segs_.size() ? cursor_ : 0;
  if (t < segs_[i].t0) i = 0;
  while (i + 1 < segs_.size() && t >= segs_[i + 1].t0) ++i;
  cursor_ = i;
  const Segment& s = segs_[i];
  double local = t - s.t0;
  if (local > s.duration) local = s.duration;  // past the end: hold the final attitude
  double phi = 0, phidot = 0;
  s.angle_rate(local, phi, phidot);
  if (t - s.t0 > s.duration) phidot = 0;
  out.q = s.kind == Segment::Kind::kHold ? s.q0 : (s.q0 * Eigen::Quaterniond(Eigen::AngleAxisd(phi, s.axis)));
  out.gyr = s.axis * phidot;
  out.acc = out.q.conjugate() * Eigen::Vector3d(0, 0, g_);
  out.pose = s.pose;
  out.is_static = s.kind == Segment::Kind::kHold || t - s.t0 >= s.duration;
}

}  // namespace imurt::sim
