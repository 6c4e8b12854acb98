// Multi-pose calibration: the gyroscope stage (rotations between poses, solve, outlier rotations, uncertainty,
// result).
#include "multi_pose_gyro.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "multi_pose_outliers.hpp"
#include "multi_pose_residuals.hpp"
#include "multi_pose_uncertainty.hpp"

namespace imurt::methods::detail {

namespace {

SolveSummary solve_gyro(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                        const std::vector<GyroPair>& pairs, const Vec9& p_init, double fixed_dt, int max_iter) {
  Scaling sc;
  sc.p0 = p_init;
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  for (const auto& pr : pairs) {
    auto* f = new GyroResidual(gyro_residual(t, raw, pr, fixed_dt, &sc));
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GyroResidual, 3, 9>(f), nullptr, x.data());
  }
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(max_iter), &problem, &sum);
  SolveSummary s;
  s.p = p_init + x;
  take_summary(sum, s);
  s.ok = sum.IsSolutionUsable() && s.p.allFinite() && std::isfinite(s.final_cost);
  return s;
}

Uncertainty gyro_uncertainty(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                             const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt, double& sigma2_out) {
  Scaling sc;
  sc.p0 = p;
  for (int j = 0; j < 3; ++j) sc.s(6 + j) = std::abs(p(6 + j));
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  for (const auto& pr : pairs) {
    auto* f = new GyroResidual(gyro_residual(t, raw, pr, fixed_dt, &sc));
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GyroResidual, 3, 9>(f), nullptr, x.data());
  }
  // R^T u_i and u_i+1 are unit vectors: their difference lies in the tangent plane of u_i+1 (its component along
  // u_i+1 is -|r|^2 / 2), so a rotation gives 2 observations, not 3 (3 per pair made the sigmas 1.25x too small).
  const double dof = 2.0 * static_cast<double>(pairs.size()) - 9.0;
  sigma2_out = dof > 0 ? 2.0 * gyro_cost(t, raw, pairs, p, fixed_dt) / dof : 0.0;
  return uncertainty(problem, x.data(), sc, sigma2_out, kGyrNames);
}

// Data-derived initial gyro scale: one common scale s (T = I) minimising the gyro cost, searched on a log grid that
// spans 0.02 .. 20 rad of rotation per median integrated raw rate, both signs, then refined by golden section.
double initial_gyro_scale(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                          const std::vector<GyroPair>& pairs, double fixed_dt, std::string& note) {
  std::vector<double> a;
  for (const auto& pr : pairs) {
    double s = 0;
    const GyroResidual f = gyro_residual(t, raw, pr, fixed_dt, nullptr);
    for (std::size_t i = pr.first; i < pr.last; ++i)
      s += f.unbiased(i).norm() * (fixed_dt > 0 ? fixed_dt : t[i + 1] - t[i]);
    a.push_back(s);
  }
  const double a_med = median(a);
  if (!(a_med > 0)) return 0;
  auto cost_of = [&](double s) {
    Vec9 p = Vec9::Zero();
    p.segment<3>(6).setConstant(s);
    return gyro_cost(t, raw, pairs, p, fixed_dt);
  };
  const int n = 31;  // ratio 1.26 between grid points over the factor-1000 span
  const double l0 = std::log(0.02 / a_med), l1 = std::log(20.0 / a_med);
  double best = std::numeric_limits<double>::infinity(), best_l = l0;
  int best_sign = 1;
  for (int sign : {1, -1})
    for (int i = 0; i < n; ++i) {
      const double l = l0 + (l1 - l0) * i / (n - 1);
      const double c = cost_of(sign * std::exp(l));
      if (c < best) {
        best = c;
        best_l = l;
        best_sign = sign;
      }
    }
  const double step = (l1 - l0) / (n - 1);
  double lo = best_l - step, hi = best_l + step;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  double c1 = hi - gr * (hi - lo), c2 = lo + gr * (hi - lo);
  double f1 = cost_of(best_sign * std::exp(c1)), f2 = cost_of(best_sign * std::exp(c2));
  for (int it = 0; it < 40; ++it) {
    if (f1 < f2) {
      hi = c2;
      c2 = c1;
      f2 = f1;
      c1 = hi - gr * (hi - lo);
      f1 = cost_of(best_sign * std::exp(c1));
    } else {
      lo = c1;
      c1 = c2;
      f1 = f2;
      c2 = lo + gr * (hi - lo);
      f2 = cost_of(best_sign * std::exp(c2));
    }
  }
  const double s = best_sign * std::exp(0.5 * (lo + hi));
  note = fmt("gyro initial scale from the data: %.6g (1/%.6g) per raw unit, common to all axes", s, 1.0 / s);
  return s;
}

// The rotations between consecutive poses (pairs with no sample between them skipped); small_turns: the first
// poses of those that turned gravity by less than 5 deg.
std::vector<GyroPair> rotation_pairs(const GyroStage& cx, const Eigen::Vector3d& gyro_bias,
                                     std::vector<std::size_t>& small_turns) {
  const bool ref = cx.opt.reference_mode;
  const std::vector<Interval>& ivs = cx.acc_fit.ivs;
  const std::vector<Eigen::Vector3d>& u = cx.poses.u;
  const std::size_t n_poses = ivs.size();
  std::vector<Eigen::Vector3d> pose_gyro_mean(n_poses);
  for (std::size_t s = 0; s < n_poses; ++s) pose_gyro_mean[s] = interval_mean(cx.gyr, ivs[s]);
  std::vector<GyroPair> pairs;
  for (std::size_t s = 0; s + 1 < n_poses; ++s) {
    GyroPair pr;
    if (ref) {
      // imu_tk: from the last sample of interval i to the sample before interval i+1 starts.
      pr.first = ivs[s].end;
      pr.last = ivs[s + 1].start - 1;
    } else {
      // A lenient threshold lets an interval's edge reach into the slow start of a rotation; integrating from half
      // a window inside each still interval (still samples add nothing but noise) keeps every bit of the rotation.
      const std::size_t h = static_cast<std::size_t>(cx.opt.window / 2);
      pr.first = std::max(ivs[s].start, ivs[s].end > h ? ivs[s].end - h : 0);
      pr.last = std::min(ivs[s + 1].end, ivs[s + 1].start + h);
    }
    pr.u0 = u[s];
    pr.u1 = u[s + 1];
    pr.pose0 = s;
    if (ref) {
      pr.bias0 = pr.bias1 = gyro_bias;
    } else {
      // The bias drifts: take it from the still poses on either side, linearly in time between them.
      pr.bias0 = pose_gyro_mean[s];
      pr.bias1 = pose_gyro_mean[s + 1];
    }
    if (pr.last <= pr.first) continue;
    if (std::acos(std::clamp(u[s].dot(u[s + 1]), -1.0, 1.0)) < 5.0 * kPi / 180.0) small_turns.push_back(s);
    pairs.push_back(pr);
  }
  return pairs;
}

// Initial gyro parameters: the user's guess (reference) or the data-derived common scale (its note added); fails
// when the gyro reads no rotation.
Status initial_gyro_params(const GyroStage& cx, const std::vector<GyroPair>& pairs, Vec9& gp0, MultiPoseResult& res) {
  if (cx.opt.reference_mode) {
    gp0 = gyr_params(cx.opt.gyr_guess);
    return {};
  }
  std::string note;
  const double s0 = initial_gyro_scale(cx.t, cx.gyr, pairs, cx.opt.gyro_dt, note);
  if (!(s0 != 0) || !std::isfinite(s0))
    return fail(
        "gyroscope: the gyro reads no rotation between the static poses (integrated rate is zero): "
        "check that the gyro file matches the acc file");
  res.notes.push_back(note);
  gp0 = Vec9::Zero();
  gp0.segment<3>(6).setConstant(s0);
  return {};
}

// Pose pairs of a solved fit for the outlier rejection: residual |R^T u0 - u1|, robust sigma from the median norm.
class GyroOutliers final : public OutlierProblem {
 public:
  GyroOutliers(const GyroStage& cx, std::vector<GyroPair>& pairs, SolveSummary& s) : cx_(cx), pairs_(pairs), s_(s) {}
  [[nodiscard]] std::size_t size() const override { return pairs_.size(); }
  [[nodiscard]] std::vector<double> abs_residuals() const override {
    std::vector<double> z;
    for (const auto& pr : pairs_)
      z.push_back((integrate_scaled(cx_.t, cx_.gyr, pr, s_.p, cx_.opt.gyro_dt).transpose() * pr.u0 - pr.u1).norm());
    return z;
  }
  // median of a 3-D Gaussian vector's norm = 1.538 sigma
  [[nodiscard]] double robust_sigma(double median_abs) const override { return median_abs / 1.538; }
  [[nodiscard]] double exact_floor() const override { return 1e-12; }
  [[nodiscard]] std::size_t id(std::size_t i) const override { return pairs_[i].pose0; }
  void remove(const std::vector<std::size_t>& idx) override { erase_indices(pairs_, idx); }
  bool resolve() override {
    const SolveSummary g2 = solve_gyro(cx_.t, cx_.gyr, pairs_, s_.p, cx_.opt.gyro_dt, cx_.opt.max_iterations);
    if (!g2.ok || !g2.converged) return false;
    s_ = g2;
    return true;
  }

 private:
  const GyroStage& cx_;
  std::vector<GyroPair>& pairs_;
  SolveSummary& s_;
};

std::vector<std::size_t> reject_gyro_outliers(const GyroStage& cx, std::vector<GyroPair>& pairs, SolveSummary& s) {
  GyroOutliers problem(cx, pairs, s);
  OutlierRule rule;
  rule.sigma = cx.opt.outlier_sigma;
  rule.max_total =
      static_cast<std::size_t>(cx.opt.max_outlier_fraction * static_cast<double>(cx.acc_fit.ivs.size() - 1));
  rule.min_kept = 4;
  return reject_outliers(problem, rule);
}

// The pairs' residuals as a function of the acc parameters and drift; the rotations do not depend on them: they are
// integrated once, at the gyro solution (same residuals as gyro_residuals).
class DirectionResiduals {
 public:
  DirectionResiduals(const GyroStage& cx, const std::vector<GyroPair>& pairs, const Vec9& pg)
      : pairs_(pairs), t_pose_(cx.poses.t_pose) {
    for (const auto& q : pairs) Rt_.emplace_back(integrate_scaled(cx.t, cx.gyr, q, pg, cx.opt.gyro_dt).transpose());
    for (const Interval& iv : cx.acc_fit.ivs) pose_mean_.push_back(interval_mean(cx.acc, iv));
  }
  Eigen::VectorXd operator()(const Vec9& pa, const Drift& dr) const {
    const corrector::TriadModel ma = acc_model(pa);
    std::vector<Eigen::Vector3d> uu(pose_mean_.size());
    for (std::size_t s = 0; s < pose_mean_.size(); ++s)
      uu[s] = ma.apply(pose_mean_[s] - dr.at(t_pose_[s])).normalized();
    Eigen::VectorXd r(3 * static_cast<Eigen::Index>(pairs_.size()));
    for (std::size_t i = 0; i < pairs_.size(); ++i)
      r.segment<3>(3 * static_cast<Eigen::Index>(i)) = Rt_[i] * uu[pairs_[i].pose0] - uu[pairs_[i].pose0 + 1];
    return r;
  }

 private:
  const std::vector<GyroPair>& pairs_;
  const std::vector<double>& t_pose_;
  std::vector<Eigen::Matrix3d> Rt_;
  std::vector<Eigen::Vector3d> pose_mean_;
};

// Adds the diagonal of the propagated covariance `extra` to the gyro variances (skipped when not finite).
template <typename Matrix>
void add_variances(const Matrix& extra, Uncertainty& gu) {
  if (extra.allFinite())
    for (int i = 0; i < 9; ++i) gu.std(i) = std::sqrt(gu.std(i) * gu.std(i) + std::max(0.0, extra(i, i)));
}

// The gravity directions come from the calibrated accelerometer: its uncertainty moves them, and with them the
// gyro solution. First-order propagation: dp_g = -(J^T J)^-1 J^T (dr/dp_a) dp_a, J = dr/dp_g, by central
// differences; cov_g += S cov_a S^T.
void propagate_acc_uncertainty(const GyroStage& cx, const std::vector<GyroPair>& pairs, const Vec9& pg,
                               Uncertainty& gu) {
  const Uncertainty& au = cx.acc_fit.u;
  const Vec9& pa = cx.acc_fit.s.p;
  const Drift& drift = cx.acc_fit.s.drift;
  const double dt = cx.opt.gyro_dt;
  const Eigen::Index nr = 3 * static_cast<Eigen::Index>(pairs.size());
  Eigen::MatrixXd Jg(nr, 9), Ja(nr, 9);
  for (int k = 0; k < 9; ++k) {
    const double d = std::max(1e-6 * std::abs(pg(k)), 1e-9);
    Vec9 pp = pg, pm = pg;
    pp(k) += d;
    pm(k) -= d;
    Jg.col(k) = (gyro_residuals(cx.t, cx.gyr, pairs, pp, dt) - gyro_residuals(cx.t, cx.gyr, pairs, pm, dt)) / (2 * d);
  }
  const DirectionResiduals directions(cx, pairs, pg);
  for (int k = 0; k < 9; ++k) {
    const double d = std::max(au.std(k), 1e-12 * std::max(1.0, std::abs(pa(k))));
    Vec9 pp = pa, pm = pa;
    pp(k) += d;
    pm(k) -= d;
    Ja.col(k) = (directions(pp, drift) - directions(pm, drift)) / (2 * d);
  }
  const Mat9 JtJ = Jg.transpose() * Jg;
  if (drift.on() && au.cov_full.rows() > 9) {
    // Drifting acc bias: every knot moves the directions of its poses too; propagate the full acc covariance.
    const Eigen::Index na = au.cov_full.rows();
    Eigen::MatrixXd Jk(nr, na);
    Jk.leftCols(9) = Ja;
    for (Eigen::Index c = 9; c < na; ++c) {
      const auto knot = static_cast<std::size_t>(1 + (c - 9) / 3);
      const auto axis = static_cast<Eigen::Index>((c - 9) % 3);
      const double d =
          std::max(std::sqrt(std::max(0.0, au.cov_full(c, c))), 1e-12 * std::max(1.0, std::abs(pa(6 + axis))));
      Drift dp = drift, dm = drift;
      dp.d[knot](axis) += d;
      dm.d[knot](axis) -= d;
      Jk.col(c) = (directions(pa, dp) - directions(pa, dm)) / (2 * d);
    }
    const Eigen::MatrixXd S = -JtJ.ldlt().solve(Jg.transpose() * Jk);
    const Eigen::MatrixXd extra = S * au.cov_full * S.transpose();
    add_variances(extra, gu);
  } else {
    const Eigen::Matrix<double, 9, 9> S = -JtJ.ldlt().solve(Jg.transpose() * Ja);
    const Mat9 extra = S * au.cov * S.transpose();
    add_variances(extra, gu);
  }
}

// RMS of the rotation residuals |R^T u0 - u1| over what the noise explains: the gravity directions' noise (acc white
// noise over each pose's samples) and the gyro's angle random walk over each rotation (its white noise, from the
// initial still interval, integrated over the rotation's samples). ~1 for a model that fits.
double gyro_noise_ratio(const GyroStage& cx, const std::vector<GyroPair>& pairs, const Vec9& pg, const Interval& init) {
  const std::size_t n = cx.t.size();
  const double dt = cx.opt.gyro_dt > 0 ? cx.opt.gyro_dt : (cx.t.back() - cx.t.front()) / static_cast<double>(n - 1);
  const Eigen::Vector3d ka = cx.acc_fit.s.p.segment<3>(3);
  const double sa2 = ka.cwiseAbs2().dot(interval_variance(cx.acc, init)) / 3.0;                // (m/s^2)^2 per sample
  const double sg2 = pg.segment<3>(6).cwiseAbs2().dot(interval_variance(cx.gyr, init)) / 3.0;  // (rad/s)^2
  const double g2 = cx.opt.gravity * cx.opt.gravity;
  double ss = 0, expected = 0;
  for (const auto& pr : pairs) {
    ss += (integrate_scaled(cx.t, cx.gyr, pr, pg, cx.opt.gyro_dt).transpose() * pr.u0 - pr.u1).squaredNorm();
    const auto n0 = static_cast<double>(cx.acc_fit.ivs[pr.pose0].size());
    const auto n1 = static_cast<double>(cx.acc_fit.ivs[pr.pose0 + 1].size());
    // Two directions across gravity: each unit vector's noise sa2 / (g^2 n), the rotation's sg2 dt^2 per step.
    expected += 2.0 * (sa2 / g2 * (1.0 / n0 + 1.0 / n1) + sg2 * dt * dt * static_cast<double>(pr.last - pr.first));
  }
  return expected > 0 ? std::sqrt(ss / expected) : 0.0;
}

calib_file::ResidualStats gyro_residual_stats(const GyroStage& cx, const std::vector<GyroPair>& pairs,
                                              const SolveSummary& gs) {
  calib_file::ResidualStats rs;
  rs.unit = "1 (unit gravity vector)";
  rs.final_cost = gs.final_cost;
  rs.count = 3 * pairs.size();
  double ss = 0, mx = 0;
  for (const auto& pr : pairs) {
    const Eigen::Vector3d d = integrate_scaled(cx.t, cx.gyr, pr, gs.p, cx.opt.gyro_dt).transpose() * pr.u0 - pr.u1;
    rs.per_pose_rms.push_back(std::sqrt(d.squaredNorm() / 3.0));
    ss += d.squaredNorm();
    mx = std::max(mx, d.cwiseAbs().maxCoeff());
  }
  rs.rms = std::sqrt(ss / static_cast<double>(rs.count));
  rs.max_abs = mx;
  return rs;
}

}  // namespace

Status gyro_stage(const GyroStage& cx, MultiPoseResult& res) {
  const MultiPoseOptions& opt = cx.opt;
  const bool ref = opt.reference_mode;
  if (opt.progress) opt.progress("gyroscope");
  const Eigen::Vector3d gyro_bias = interval_mean(cx.gyr, res.init_interval);
  std::vector<std::size_t> small_turns;
  std::vector<GyroPair> pairs = rotation_pairs(cx, gyro_bias, small_turns);
  if (pairs.size() < 4)
    return fail("gyroscope calibration needs at least 4 rotations between static poses, got " +
                std::to_string(pairs.size()));
  if (small_turns.size() * 4 > pairs.size())
    res.warnings.push_back(std::to_string(small_turns.size()) + " of " + std::to_string(pairs.size()) +
                           " rotations turned gravity by less than 5 deg (mostly about the vertical, which the "
                           "residual cannot see): rotate about horizontal axes too");
  Vec9 gp0;
  if (Status s = initial_gyro_params(cx, pairs, gp0, res); !s) return s;
  SolveSummary gs = solve_gyro(cx.t, cx.gyr, pairs, gp0, opt.gyro_dt, opt.max_iterations);
  std::vector<std::size_t> rejected;
  if (gs.ok && !ref) rejected = reject_gyro_outliers(cx, pairs, gs);
  if (!gs.ok)
    return fail("gyroscope solver failed (" + gs.termination + ")" +
                (ref ? ": check the initial gyro scale guess, or run without --reference-mode (data-derived start)"
                     : ": too few or too similar rotations between static poses"));
  if (!gs.converged) {
    const std::string why = "gyroscope solver did not converge in " + std::to_string(gs.iterations) + " iterations (" +
                            gs.termination + ")";
    if (!ref) return fail(why + ": too few or too similar rotations between static poses");
    res.warnings.push_back(why + ": imu_tk would take this result; written, but not to be trusted");
    if (res.untrusted.empty()) res.untrusted = why;
  }
  double gsigma2 = 0;
  Uncertainty gu = gyro_uncertainty(cx.t, cx.gyr, pairs, gs.p, opt.gyro_dt, gsigma2);
  if (!gu.ok && !ref)
    return fail("gyroscope calibration is not determined by these rotations: " + gu.why +
                ". Rotate about all three axes between poses");
  if (!gu.ok) res.warnings.push_back("gyroscope standard deviations unavailable: " + gu.why);
  if (gu.ok && cx.acc_fit.u.ok) propagate_acc_uncertainty(cx, pairs, gs.p, gu);
  if (!(gs.p.segment<3>(6).array().abs() > 0).all())
    return fail("gyroscope scale converged to zero: the rotations do not determine it");
  fill_fit(res.gyr, gyr_model(gs.p, gyro_bias), gs, rejected, gu, gyr_std);
  if (gu.ok) {
    // Bias std: the mean of a still interval; sample scatter / sqrt(n) (white noise).
    const Eigen::Vector3d var = interval_variance(cx.gyr, res.init_interval);
    res.gyr.std.b = (var / static_cast<double>(res.init_interval.size())).cwiseSqrt();
  }
  res.gyr.residuals = gyro_residual_stats(cx, pairs, gs);
  res.gyr.noise_ratio = gyro_noise_ratio(cx, pairs, gs.p, res.init_interval);
  if (!rejected.empty())
    res.warnings.push_back("gyroscope: rejected " + std::to_string(rejected.size()) +
                           " outlier rotation(s) (from pose i to i+1, i = " + interval_list(rejected) + ")");
  if (gu.condition > 1e3)
    res.warnings.push_back(
        fmt("gyroscope rotations excite the parameters poorly (condition number %.3g); weakest combination: ",
            gu.condition) +
        gu.weakest);
  return {};
}

}  // namespace imurt::methods::detail
