// Multi-pose calibration: misalignment matrices, rotation integration and the gyro residuals in double.
#include "multi_pose_residuals.hpp"

namespace imurt::methods {

Eigen::Matrix3d acc_T(double yz, double zy, double zx) {
  Eigen::Matrix3d T;
  T << 1, -yz, zy, 0, 1, -zx, 0, 0, 1;
  return T;
}

Eigen::Matrix3d gyr_T(double yz, double zy, double zx, double xz, double xy, double yx) {
  Eigen::Matrix3d T;
  T << 1, -yz, zy, xz, 1, -zx, -xy, yx, 1;
  return T;
}

Eigen::Matrix3d integrate_rotation(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& w,
                                   std::size_t first, std::size_t last, double fixed_dt) {
  Eigen::Vector4d q(1, 0, 0, 0);
  for (std::size_t i = first; i < last && i + 1 < w.size(); ++i)
    detail::rk4_step<double>(q, w[i], w[i + 1], fixed_dt > 0 ? fixed_dt : t_s[i + 1] - t_s[i]);
  return detail::quat_to_R<double>(q);
}

namespace detail {

GyroResidual gyro_residual(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw, const GyroPair& pr,
                           double fixed_dt, const Scaling* sc) {
  return GyroResidual{&t, &raw, pr.first, pr.last, pr.bias0, pr.bias1, pr.u0, pr.u1, fixed_dt, sc};
}

Eigen::Matrix3d integrate_scaled(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                                 const GyroPair& pr, const Vec9& p, double fixed_dt) {
  Scaling sc;
  sc.p0 = p;
  const GyroResidual f = gyro_residual(t, raw, pr, fixed_dt, &sc);
  Eigen::Vector4d q(1, 0, 0, 0);
  Eigen::Vector3d w0 = apply_gyr<double>(p.data(), f.unbiased(pr.first));
  for (std::size_t i = pr.first; i < pr.last; ++i) {
    const Eigen::Vector3d w1 = apply_gyr<double>(p.data(), f.unbiased(i + 1));
    rk4_step<double>(q, w0, w1, fixed_dt > 0 ? fixed_dt : t[i + 1] - t[i]);
    w0 = w1;
  }
  return quat_to_R<double>(q);
}

double gyro_cost(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                 const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt) {
  double c = 0;
  for (const auto& pr : pairs)
    c += (integrate_scaled(t, raw, pr, p, fixed_dt).transpose() * pr.u0 - pr.u1).squaredNorm();
  return 0.5 * c;
}

Eigen::VectorXd gyro_residuals(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                               const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt) {
  Eigen::VectorXd r(3 * static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i)
    r.segment<3>(3 * static_cast<Eigen::Index>(i)) =
        integrate_scaled(t, raw, pairs[i], p, fixed_dt).transpose() * pairs[i].u0 - pairs[i].u1;
  return r;
}

}  // namespace detail

}  // namespace imurt::methods
