// Exact (optionally noisy) synthetic recordings for the calibration-method tests: static poses joined by rotations
// about a fixed body axis whose rate is linear between samples, so the true rotation is known in closed form.
#pragma once

#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "imurt/corrector/model.hpp"

namespace synth {

struct Recording {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> acc, gyr;  // raw
};

struct Truth {
  imurt::corrector::TriadModel acc, gyr;
  double g = 9.80665;
  double rate_hz = 100;
  double acc_noise = 0, gyr_noise = 0;                      // per-sample std, raw units
  Eigen::Vector3d acc_bias_rate = Eigen::Vector3d::Zero();  // acc bias drift, raw units per s: b(t) = b + rate t
};

inline Truth default_truth() {
  Truth tr;
  tr.acc.T << 1, -0.0021, 0.0034, 0, 1, -0.0017, 0, 0, 1;
  tr.acc.K << 1.0 / 415.0, 1.0 / 413.0, 1.0 / 415.5;
  tr.acc.b << 33120, 33270, 32360;
  tr.gyr.T << 1, -0.0031, 0.0022, 0.0012, 1, -0.0041, -0.0023, 0.0032, 1;
  tr.gyr.K << 1.0 / 4778.0, 1.0 / 4758.0, 1.0 / 4766.0;
  tr.gyr.b << 32777, 32460, 32512;
  return tr;
}

class Builder {
 public:
  explicit Builder(const Truth& tr, unsigned seed = 1) : tr_(tr), rng_(seed) {}

  void hold(double seconds) {
    const auto n = static_cast<int>(seconds * tr_.rate_hz);
    for (int i = 0; i < n; ++i) push(Eigen::Vector3d::Zero());
  }
  /// Rotates to the attitude R_new (sensor -> world) about a fixed body axis in `seconds`.
  void move_to(const Eigen::Matrix3d& R_new, double seconds) {
    const Eigen::AngleAxisd aa(R_.transpose() * R_new);
    const auto n = static_cast<int>(seconds * tr_.rate_hz);
    const double dt = 1.0 / tr_.rate_hz;
    // Raised-cosine rate sampled at the sample times; scaled so that its trapezoid integral is the angle exactly.
    std::vector<double> w(static_cast<std::size_t>(n) + 1);
    double integral = 0;
    for (int i = 0; i <= n; ++i) w[static_cast<std::size_t>(i)] = 1 - std::cos(2 * M_PI * i / n);
    for (int i = 0; i < n; ++i)
      integral += 0.5 * (w[static_cast<std::size_t>(i)] + w[static_cast<std::size_t>(i) + 1]) * dt;
    const Eigen::Matrix3d R0 = R_;
    double theta = 0;
    // The last held sample has rate w[0] = 0; emit samples 1..n (sample n has rate 0 again: the next hold).
    for (int i = 1; i <= n; ++i) {
      const double wi = w[static_cast<std::size_t>(i)] * aa.angle() / integral;
      const double wp = w[static_cast<std::size_t>(i) - 1] * aa.angle() / integral;
      theta += 0.5 * (wi + wp) * dt;
      R_ = R0 * Eigen::AngleAxisd(theta, aa.axis()).toRotationMatrix();
      push(aa.axis() * wi);
    }
    R_ = R_new;
  }
  Recording take() { return rec_; }
  const Eigen::Matrix3d& attitude() const { return R_; }

 private:
  void push(const Eigen::Vector3d& w_body) {
    const Eigen::Vector3d f = R_.transpose() * Eigen::Vector3d(0, 0, tr_.g);
    Eigen::Vector3d a = tr_.acc.invert(f), g = tr_.gyr.invert(w_body);
    a += tr_.acc_bias_rate * (static_cast<double>(rec_.t.size()) / tr_.rate_hz);
    if (tr_.acc_noise > 0)
      for (int j = 0; j < 3; ++j) a(j) += tr_.acc_noise * nd_(rng_);
    if (tr_.gyr_noise > 0)
      for (int j = 0; j < 3; ++j) g(j) += tr_.gyr_noise * nd_(rng_);
    rec_.t.push_back(static_cast<double>(rec_.t.size()) / tr_.rate_hz);
    rec_.acc.push_back(a);
    rec_.gyr.push_back(g);
  }
  Truth tr_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> nd_{0.0, 1.0};
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Recording rec_;
};

/// Random attitudes: a multi-pose protocol (initial static, then `poses` attitudes).
inline Recording multi_pose(const Truth& tr, int poses, unsigned seed = 7, double init_s = 30, double hold_s = 3,
                            double move_s = 1.5) {
  Builder b(tr, seed);
  std::mt19937_64 rng(seed * 7919u + 1);
  std::normal_distribution<double> nd;
  b.hold(init_s);
  for (int p = 0; p < poses; ++p) {
    const Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
    b.move_to(q.normalized().toRotationMatrix(), move_s);
    b.hold(hold_s);
  }
  return b.take();
}

/// Six faces (+z up first), each held `hold_s`.
inline Recording six_face(const Truth& tr, double hold_s = 5, unsigned seed = 3) {
  Builder b(tr, seed);
  const Eigen::Vector3d up_axes[6] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  b.hold(hold_s);
  for (int f = 1; f < 6; ++f) {
    // Attitude whose sensor axis up_axes[f] points to world +z.
    const Eigen::Matrix3d R =
        Eigen::Quaterniond::FromTwoVectors(up_axes[f], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    b.move_to(R, 2.0);
    b.hold(hold_s);
  }
  return b.take();
}

}  // namespace synth
