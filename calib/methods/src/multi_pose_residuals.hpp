// Multi-pose calibration, private: the residuals. Templated kernels (double and ceres::Jet) and the Ceres cost
// functors over scaled parameters x, p = p0 + s .* x, so that the covariance is computed on a well-conditioned
// Jacobian whatever the raw units; and the gyro residuals evaluated in double.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

#include "multi_pose_detail.hpp"

namespace imurt::methods::detail {

// ---- templated kernels (double and ceres::Jet) ----

template <typename J>
Eigen::Matrix<J, 3, 1> apply_acc(const J* p, const Eigen::Vector3d& raw) {
  const J x = (J(raw(0)) - p[6]) * p[3], y = (J(raw(1)) - p[7]) * p[4], z = (J(raw(2)) - p[8]) * p[5];
  return {x - p[0] * y + p[1] * z, y - p[2] * z, z};
}

template <typename J>
Eigen::Matrix<J, 3, 1> apply_gyr(const J* p, const Eigen::Matrix<J, 3, 1>& v) {
  const J x = v(0) * p[6], y = v(1) * p[7], z = v(2) * p[8];
  return {x - p[0] * y + p[1] * z, p[3] * x + y - p[2] * z, -p[4] * x + p[5] * y + z};
}

// q = (w, x, y, z); dq/dt = 0.5 q (x) (0, omega), body rates.
template <typename J>
Eigen::Matrix<J, 4, 1> qdot(const Eigen::Matrix<J, 4, 1>& q, const Eigen::Matrix<J, 3, 1>& w) {
  Eigen::Matrix<J, 4, 1> d;
  d(0) = -q(1) * w(0) - q(2) * w(1) - q(3) * w(2);
  d(1) = q(0) * w(0) + q(2) * w(2) - q(3) * w(1);
  d(2) = q(0) * w(1) + q(3) * w(0) - q(1) * w(2);
  d(3) = q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
  return J(0.5) * d;
}

template <typename J>
void rk4_step(Eigen::Matrix<J, 4, 1>& q, const Eigen::Matrix<J, 3, 1>& w0, const Eigen::Matrix<J, 3, 1>& w1,
              double dt) {
  const Eigen::Matrix<J, 3, 1> wm = J(0.5) * (w0 + w1);
  const J h(dt), h2(0.5 * dt);
  const Eigen::Matrix<J, 4, 1> k1 = qdot<J>(q, w0);
  const Eigen::Matrix<J, 4, 1> k2 = qdot<J>(q + h2 * k1, wm);
  const Eigen::Matrix<J, 4, 1> k3 = qdot<J>(q + h2 * k2, wm);
  const Eigen::Matrix<J, 4, 1> k4 = qdot<J>(q + h * k3, w1);
  q += h * (J(1.0 / 6.0) * k1 + J(1.0 / 3.0) * k2 + J(1.0 / 3.0) * k3 + J(1.0 / 6.0) * k4);
  using std::sqrt;
  q /= sqrt(q.squaredNorm());
}

template <typename J>
Eigen::Matrix<J, 3, 3> quat_to_R(const Eigen::Matrix<J, 4, 1>& q) {
  const J &w = q(0), &x = q(1), &y = q(2), &z = q(3);
  Eigen::Matrix<J, 3, 3> R;
  R << J(1) - J(2) * (y * y + z * z), J(2) * (x * y - w * z), J(2) * (x * z + w * y),  //
      J(2) * (x * y + w * z), J(1) - J(2) * (x * x + z * z), J(2) * (y * z - w * x),   //
      J(2) * (x * z - w * y), J(2) * (y * z + w * x), J(1) - J(2) * (x * x + y * y);
  return R;
}

// ---- cost functors over scaled parameters x: p = p0 + s .* x ----

struct Scaling {
  Vec9 p0 = Vec9::Zero();
  Vec9 s = Vec9::Ones();
  template <typename J>
  void params(const J* x, J* p) const {
    for (int i = 0; i < 9; ++i) p[i] = J(p0(i)) + J(s(i)) * x[i];
  }
};

struct AccResidual {
  Eigen::Vector3d raw;  // one sample (reference) or an interval mean (default)
  double weight = 1;    // sqrt(sample count) for means
  double g = 9.80665;
  const Scaling* sc = nullptr;
  template <typename J>
  bool operator()(const J* const x, J* r) const {
    J p[9];
    sc->params(x, p);
    const Eigen::Matrix<J, 3, 1> a = apply_acc<J>(p, raw);
    using std::sqrt;
    r[0] = J(weight) * (J(g) - sqrt(a.squaredNorm()));
    return true;
  }
};

// One pose mean against |g| with the bias at the pose's time: b = p_b + off + ds .* ((1 - f) d_j + f d_{j+1}), where
// off is a fixed offset (the fitted drift, when linearising around a solution) and d_0 is not a parameter (it is
// the bias in p): the two-block form serves segment 0, the three-block form the others.
struct AccDriftResidual {
  Eigen::Vector3d raw;  // interval mean minus the fixed offset
  double weight = 1;
  double g = 9.80665;
  double f = 0;
  Eigen::Vector3d ds = Eigen::Vector3d::Ones();
  const Scaling* sc = nullptr;
  template <typename J>
  bool eval(const J* x, const J* d0, const J* d1, J* r) const {
    J p[9];
    sc->params(x, p);
    for (int k = 0; k < 3; ++k) {
      const J dk = d0 ? J(1.0 - f) * d0[k] + J(f) * d1[k] : J(f) * d1[k];
      p[6 + k] += J(ds(k)) * dk;
    }
    const Eigen::Matrix<J, 3, 1> a = apply_acc<J>(p, raw);
    using std::sqrt;
    r[0] = J(weight) * (J(g) - sqrt(a.squaredNorm()));
    return true;
  }
  template <typename J>
  bool operator()(const J* const x, const J* const d1, J* r) const {
    return eval<J>(x, nullptr, d1, r);
  }
  template <typename J>
  bool operator()(const J* const x, const J* const d0, const J* const d1, J* r) const {
    return eval<J>(x, d0, d1, r);
  }
};

// Random-walk prior on consecutive knots: r = w .* (d_b - d_a) (d_a absent: the first knot, which is the bias in p).
struct KnotPrior {
  Eigen::Vector3d w =
      Eigen::Vector3d::Zero();  // per axis: sigma_white * scale / (K_rw sqrt(D)), in the residual's unit
  template <typename J>
  bool operator()(const J* const db, J* r) const {
    for (int k = 0; k < 3; ++k) r[k] = J(w(k)) * db[k];
    return true;
  }
  template <typename J>
  bool operator()(const J* const da, const J* const db, J* r) const {
    for (int k = 0; k < 3; ++k) r[k] = J(w(k)) * (db[k] - da[k]);
    return true;
  }
};

struct GyroResidual {
  const std::vector<double>* t = nullptr;
  const std::vector<Eigen::Vector3d>* raw = nullptr;
  std::size_t first = 0, last = 0;  // integrate samples [first, last]
  Eigen::Vector3d bias0, bias1;     // bias at t[first] and t[last], linearly interpolated between
  Eigen::Vector3d u0, u1;           // gravity directions of the two poses
  double fixed_dt = 0;
  const Scaling* sc = nullptr;

  Eigen::Vector3d unbiased(std::size_t i) const {
    const double t0 = (*t)[first], t1 = (*t)[last];
    const double f = t1 > t0 ? ((*t)[i] - t0) / (t1 - t0) : 0.0;
    return (*raw)[i] - (bias0 + f * (bias1 - bias0));
  }
  template <typename J>
  bool operator()(const J* const x, J* r) const {
    J p[9];
    sc->params(x, p);
    // M = T K once per evaluation; the bias-free raw rates stay double (Jet x double is cheap).
    Eigen::Matrix<J, 3, 3> M;
    M << p[6], -p[0] * p[7], p[1] * p[8],  //
        p[3] * p[6], p[7], -p[2] * p[8],   //
        -p[4] * p[6], p[5] * p[7], p[8];
    auto rate = [&](std::size_t i) -> Eigen::Matrix<J, 3, 1> {
      const Eigen::Vector3d v = unbiased(i);
      return M.col(0) * v(0) + M.col(1) * v(1) + M.col(2) * v(2);
    };
    Eigen::Matrix<J, 4, 1> q(J(1), J(0), J(0), J(0));
    Eigen::Matrix<J, 3, 1> w0 = rate(first);
    for (std::size_t i = first; i < last; ++i) {
      const Eigen::Matrix<J, 3, 1> w1 = rate(i + 1);
      const double dt = fixed_dt > 0 ? fixed_dt : (*t)[i + 1] - (*t)[i];
      rk4_step<J>(q, w0, w1, dt);
      w0 = w1;
    }
    const Eigen::Matrix<J, 3, 1> d = quat_to_R<J>(q).transpose() * u0.cast<J>() - u1.cast<J>();
    r[0] = d(0);
    r[1] = d(1);
    r[2] = d(2);
    return true;
  }
};

// ---- gyro residuals in double ----

/// The rotation between two consecutive static poses: samples [first, last] integrated, the bias linear in time from
/// bias0 to bias1, the gravity directions u0 and u1 of the poses pose0 and pose0 + 1.
struct GyroPair {
  std::size_t first, last;
  Eigen::Vector3d bias0, bias1, u0, u1;
  std::size_t pose0;
};

/// GyroResidual's functor for one pair.
GyroResidual gyro_residual(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw, const GyroPair& pr,
                           double fixed_dt, const Scaling* sc);
/// Rotation over the pair with the gyro parameters p (R maps the final body frame to the initial one).
Eigen::Matrix3d integrate_scaled(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                                 const GyroPair& pr, const Vec9& p, double fixed_dt);
/// 0.5 sum |R^T u0 - u1|^2 over the pairs.
double gyro_cost(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                 const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt);
/// R^T u0 - u1 of every pair, stacked.
Eigen::VectorXd gyro_residuals(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                               const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt);

}  // namespace imurt::methods::detail
