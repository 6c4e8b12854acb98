// Multi-pose calibration: the accelerometer stage (solve, outlier poses, uncertainty, result).
#include "multi_pose_acc.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "multi_pose_outliers.hpp"
#include "multi_pose_residuals.hpp"
#include "multi_pose_uncertainty.hpp"

namespace imurt::methods::detail {

namespace {

// Moves the bias in p to the mean of b(t) over the observations (drift then relative to that mean).
void to_mean_bias(const AccInput& in, AccSolve& s) {
  if (!s.drift.on()) return;
  const std::vector<double> c = knot_mean_weights(in.tau, in.t, in.weight);
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < c.size(); ++k) m += c[k] * s.drift.d[k];
  s.p.segment<3>(6) += m;
  for (auto& d : s.drift.d) d -= m;
}

// Poses of a solved fit for the outlier rejection: residual w (|g| - |T K (a - b(t))|), robust sigma 1.4826 MAD.
class AccOutliers final : public OutlierProblem {
 public:
  AccOutliers(AccInput& in, AccSolve& s, double g, int max_iter) : in_(in), s_(s), g_(g), max_iter_(max_iter) {}
  [[nodiscard]] std::size_t size() const override { return in_.obs.size(); }
  [[nodiscard]] std::vector<double> abs_residuals() const override {
    std::vector<double> z;
    for (std::size_t i = 0; i < in_.obs.size(); ++i)
      z.push_back(std::abs(in_.weight[i] * (g_ - apply_acc<double>(s_.p.data(), debiased(in_, i, s_.drift)).norm())));
    return z;
  }
  [[nodiscard]] double robust_sigma(double median_abs) const override { return 1.4826 * median_abs; }
  [[nodiscard]] double exact_floor() const override { return 1e-12 * g_ * in_.weight[0]; }
  [[nodiscard]] std::size_t id(std::size_t i) const override { return in_.pose[i]; }
  void remove(const std::vector<std::size_t>& idx) override {
    erase_indices(in_.obs, idx);
    erase_indices(in_.weight, idx);
    erase_indices(in_.pose, idx);
    if (!in_.t.empty()) erase_indices(in_.t, idx);
    if (!in_.scatter.empty()) erase_indices(in_.scatter, idx);
    if (!in_.scatter_dof.empty()) erase_indices(in_.scatter_dof, idx);
    if (!in_.span.empty()) erase_indices(in_.span, idx);
  }
  bool resolve() override {
    const AccSolve s2 = solve_acc(in_, g_, s_.p, max_iter_, &s_.drift);
    if (!s2.ok || !s2.converged) return false;
    s_ = s2;
    return true;
  }

 private:
  AccInput& in_;
  AccSolve& s_;
  double g_;
  int max_iter_;
};

// Scaling of the uncertainty problem around p: misalignments 1, scales K, biases g / K.
Scaling acc_scaling(const Vec9& p, double g) {
  Scaling sc;
  sc.p0 = p;
  for (int j = 0; j < 3; ++j) {
    sc.s(j) = 1.0;
    sc.s(3 + j) = std::abs(p(3 + j));
    sc.s(6 + j) = g / std::abs(p(3 + j));
  }
  return sc;
}

// Pooled within-pose variance of the samples along each pose's gravity direction, in residual units (m/s^2)^2:
// sum_i u_i^T A S_i A^T u_i / sum_i (n_i - 1), A = T K, S_i the scatter of pose i. For white noise it is the
// variance of sqrt(n_i) x (the pose mean's residual), i.e. the sigma^2 of the weighted residuals, known to
// ~1/sqrt(samples) instead of ~1/sqrt(poses - 9). 0 when the input has no scatter (reference mode).
double pooled_white_variance(const AccInput& in, const Vec9& p, const Drift& dr) {
  if (in.scatter.size() != in.obs.size()) return 0;
  const corrector::TriadModel m = acc_model(p);
  const Eigen::Matrix3d A = m.T * m.K.asDiagonal();
  double v = 0, n = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    const Eigen::Vector3d u = m.apply(debiased(in, i, dr)).normalized();
    const Eigen::Vector3d w = A.transpose() * u;
    v += w.dot(in.scatter[i] * w);
    n += in.scatter_dof[i];
  }
  return n > 0 ? v / n : 0;
}

// sigma^2 of the weighted pose residuals: the white noise measured within the poses, or the residuals' own
// RSS / (poses - unknowns) where that is larger (errors that are not white: model errors, an unmodelled drift).
// From the residuals alone, sigma^2 has only poses - 9 degrees of freedom (31 for 40 poses: z then follows
// Student's t, RMS sqrt(31/29) = 1.034) and the threshold search, which keeps the k of the smallest sigmas,
// picks the low draws of that noisy estimate.
double pose_sigma2(double resid, double white) {
  return white > 0 ? std::max(white, resid) : resid;
}

// Adds to u.cov what the bias random walk K (in.rw, m/s^2/sqrt(s)) does to a constant-bias fit: the pose means'
// bias errors beta_i are correlated, cov(beta_i, beta_j) = K^2 / K_a^2 x (mean time of the earlier pose - t0) for
// two poses (K^2 / K_a^2 (t_start - t0 + span / 3) for a pose with itself), which weighting by sqrt(n) treats as
// white. The fit is linear in them near the solution: dx = -(J^T J)^-1 J^T e with e_i = w_i h_i^T beta_i,
// h_i = A^T u_i (A = T K, u_i the pose's gravity direction), so cov(dx) gains C J^T G J C, C = (J^T J)^-1,
// G_ij = w_i w_j h_i^T cov(beta_i, beta_j) h_j. The walk's mean over the still samples is part of the bias the record
// saw (what the model's b estimates): a constant shift of every beta_i moves only b, so beta is centred on it.
void add_random_walk_covariance(const AccInput& in, double g, const Vec9& p, const Scaling& sc, Uncertainty& u) {
  const std::size_t n = in.obs.size();
  if (!(in.rw > 0) || in.span.size() != n || !u.ok) return;
  Eigen::MatrixXd J(static_cast<Eigen::Index>(n), 9);
  Vec9 x = Vec9::Zero();
  const double* params[] = {x.data()};
  for (std::size_t i = 0; i < n; ++i) {
    const ceres::AutoDiffCostFunction<AccResidual, 1, 9> f(new AccResidual{in.obs[i], in.weight[i], g, &sc});
    double r = 0;
    Eigen::Matrix<double, 1, 9, Eigen::RowMajor> row;
    double* jac[] = {row.data()};
    f.Evaluate(params, &r, jac);
    J.row(static_cast<Eigen::Index>(i)) = row;
  }
  const corrector::TriadModel m = acc_model(p);
  const Eigen::Matrix3d A = m.T * m.K.asDiagonal();
  const Eigen::Vector3d kr = (in.rw * m.K.cwiseInverse()).cwiseAbs2();  // per-axis walk variance rate, raw^2/s
  std::vector<Eigen::Vector3d> h(n);
  std::vector<double> t_mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    h[i] = A.transpose() * m.apply(in.obs[i]).normalized();
    t_mean[i] = in.t[i] - in.t0;
  }
  // Walk covariance between the poses, then centred on its mean over the still samples (weights n_k / sum n).
  const auto N = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd c(N, N);
  Eigen::VectorXd pi(N);
  for (std::size_t i = 0; i < n; ++i) {
    pi(static_cast<Eigen::Index>(i)) = in.scatter_dof[i] + 1.0;
    for (std::size_t j = 0; j < n; ++j)
      c(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          i == j ? t_mean[i] - in.span[i] / 6.0 : std::min(t_mean[i], t_mean[j]);
  }
  pi /= pi.sum();
  const Eigen::VectorXd cbar = c * pi;
  c.rowwise() -= cbar.transpose();
  c.colwise() -= cbar;
  c.array() += pi.dot(cbar);
  Eigen::MatrixXd G(N, N);
  for (Eigen::Index i = 0; i < N; ++i)
    for (Eigen::Index j = 0; j < N; ++j)
      G(i, j) = in.weight[static_cast<std::size_t>(i)] * in.weight[static_cast<std::size_t>(j)] * c(i, j) *
                h[static_cast<std::size_t>(i)].dot(kr.cwiseProduct(h[static_cast<std::size_t>(j)]));
  const Mat9 JtJ = J.transpose() * J;
  const Eigen::Matrix<double, 9, Eigen::Dynamic> CJt = JtJ.ldlt().solve(J.transpose());
  const Mat9 extra = CJt * G * CJt.transpose();
  if (!extra.allFinite()) return;
  u.cov += sc.s.asDiagonal() * extra * sc.s.asDiagonal();
  with_standard_deviations(u);
}

// Uncertainty of an acc solution with a constant bias.
Uncertainty acc_uncertainty_constant(const AccInput& in, double g, const Vec9& p, double& sigma2_out) {
  const Scaling sc = acc_scaling(p, g);
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  double ss = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    AccResidual f{in.obs[i], in.weight[i], g, &sc};
    double r = 0;
    f(x.data(), &r);
    ss += r * r;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccResidual, 1, 9>(new AccResidual(f)), nullptr, x.data());
  }
  const double dof = static_cast<double>(in.obs.size()) - 9.0;
  sigma2_out = pose_sigma2(dof > 0 ? ss / dof : 0.0, pooled_white_variance(in, p, Drift{}));
  Uncertainty u = uncertainty(problem, x.data(), sc, sigma2_out, kAccNames);
  add_random_walk_covariance(in, g, p, sc, u);
  return u;
}

// Maps the covariance C of (x, delta_1..delta_m) of the drifting-bias problem to that of p with b the mean,
// b_mean = p_b + s_b (x_b + sum_k c_k delta_k), and to the unscaled full covariance.
void map_drift_covariance(const Eigen::MatrixXd& C, const Scaling& sc, const Eigen::Vector3d& ds,
                          const std::vector<double>& c, std::size_t m, double sigma2, Uncertainty& u) {
  const Eigen::Index n = C.rows();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(9, n);
  for (int i = 0; i < 9; ++i) L(i, i) = sc.s(i);
  for (std::size_t k = 1; k <= m; ++k)
    for (int a = 0; a < 3; ++a) L(6 + a, 9 + 3 * static_cast<Eigen::Index>(k - 1) + a) = c[k] * ds(a);
  u.cov = sigma2 * L * C * L.transpose();
  Eigen::VectorXd D(n);
  for (int i = 0; i < 9; ++i) D(i) = sc.s(i);
  for (Eigen::Index i = 9; i < n; ++i) D(i) = ds((i - 9) % 3);
  u.cov_full = sigma2 * D.asDiagonal() * C * D.asDiagonal();
}

std::vector<double> acc_pose_residuals(const AccInput& in, double g, const Vec9& p, const Drift& dr,
                                       std::size_t n_poses, bool weighted) {
  std::vector<double> ss(n_poses, 0.0), n(n_poses, 0.0);
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    const double r = g - apply_acc<double>(p.data(), debiased(in, i, dr)).norm();
    ss[in.pose[i]] += (weighted ? in.weight[i] * in.weight[i] : 1.0) * r * r;
    n[in.pose[i]] += 1.0;
  }
  for (std::size_t k = 0; k < n_poses; ++k) ss[k] = n[k] > 0 ? std::sqrt(ss[k] / n[k]) : 0.0;
  return ss;
}

// Groups of poses within tol_deg of each other (directions u), as text; empty when all distinct.
std::string similar_poses(const std::vector<Eigen::Vector3d>& u, double tol_deg, std::size_t& distinct) {
  const double cos_tol = std::cos(tol_deg * kPi / 180.0);
  std::vector<int> group(u.size(), -1);
  std::string out;
  distinct = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (group[i] >= 0) continue;
    group[i] = static_cast<int>(distinct++);
    std::string members = std::to_string(i);
    int count = 1;
    for (std::size_t j = i + 1; j < u.size(); ++j)
      if (group[j] < 0 && u[i].dot(u[j]) > cos_tol) {
        group[j] = group[i];
        members += ',';
        members += std::to_string(j);
        ++count;
      }
    if (count > 1) {
      if (!out.empty()) out += "; ";
      out += '{';
      out += members;
      out += '}';
    }
  }
  return out;
}

// Residuals of the chosen fit: over its observations, and per pose (the rejected ones re-filled so the list covers
// every pose).
calib_file::ResidualStats acc_residual_stats(const AccFit& best, const corrector::TriadModel& model,
                                             const std::vector<double>& t_pose, const std::vector<Eigen::Vector3d>& acc,
                                             const MultiPoseOptions& opt) {
  const Drift& drift = best.s.drift;
  calib_file::ResidualStats rs;
  rs.unit = "m/s^2";
  rs.final_cost = best.s.final_cost;
  rs.count = best.in.obs.size();
  // Per pose: RMS of |g| - |T K (a - b)| over that pose's observations (samples or mean), unweighted, in m/s^2.
  rs.per_pose_rms = acc_pose_residuals(best.in, opt.gravity, best.s.p, drift, best.ivs.size(), false);
  double ss = 0, mx = 0;
  for (std::size_t i = 0; i < best.in.obs.size(); ++i) {
    const double r = opt.gravity - apply_acc<double>(best.s.p.data(), debiased(best.in, i, drift)).norm();
    ss += r * r;
    mx = std::max(mx, std::abs(r));
  }
  rs.rms = std::sqrt(ss / static_cast<double>(best.in.obs.size()));
  rs.max_abs = mx;
  if (!opt.reference_mode) {
    // Re-fill the rejected poses' residuals (they are not in best.in) so the list covers every pose.
    for (std::size_t k : best.rejected)
      rs.per_pose_rms[k] =
          std::abs(opt.gravity - model.apply(interval_mean(acc, best.ivs[k]) - drift.at(t_pose[k])).norm());
  }
  return rs;
}

}  // namespace

double mean_time(const std::vector<double>& t, const Interval& iv) {
  double ts = 0;
  for (std::size_t j = iv.start; j <= iv.end; ++j) ts += t[j];
  return ts / static_cast<double>(iv.size());
}

Eigen::Vector3d debiased(const AccInput& in, std::size_t i, const Drift& dr) {
  return dr.on() ? Eigen::Vector3d(in.obs[i] - dr.at(in.t[i])) : in.obs[i];
}

AccSolve solve_acc(const AccInput& in, double g, const Vec9& p_init, int max_iter, const Drift* warm) {
  Scaling sc;
  sc.p0 = p_init;  // solve in raw parameters (x = p - p0), as imu_tk does: LM iterates are then imu_tk's
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  const bool drift = in.tau.size() >= 2;
  // Drifting bias: p_b is b at the first knot; blocks d_1..d_m are the knot values relative to it.
  std::vector<Eigen::Vector3d> d(drift ? in.tau.size() : 0, Eigen::Vector3d::Zero());
  if (drift && warm && warm->d.size() == d.size()) {
    sc.p0.segment<3>(6) += warm->d[0];
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = warm->d[k] - warm->d[0];
  }
  if (!drift) {
    for (std::size_t i = 0; i < in.obs.size(); ++i) {
      auto* f = new AccResidual{in.obs[i], in.weight[i], g, &sc};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccResidual, 1, 9>(f), nullptr, x.data());
    }
  } else {
    problem.AddParameterBlock(x.data(), 9);
    for (std::size_t k = 1; k < d.size(); ++k) problem.AddParameterBlock(d[k].data(), 3);
    const Drift knots{in.tau, {}};
    for (std::size_t i = 0; i < in.obs.size(); ++i) {
      std::size_t j = 0;
      double f = 0;
      knots.locate(in.t[i], j, f);
      // d_j and d_{j+1} enter as (1 - f) d_j + f d_{j+1} around their start values: fixed part in the observation.
      auto* r = new AccDriftResidual{in.obs[i], in.weight[i], g, f, Eigen::Vector3d::Ones(), &sc};
      if (j == 0)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3>(r), nullptr, x.data(),
                                 d[1].data());
      else
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3, 3>(r), nullptr, x.data(),
                                 d[j].data(), d[j + 1].data());
    }
    if (in.prior()) {
      std::vector<double*> blocks;
      blocks.reserve(d.size());
      for (auto& v : d) blocks.push_back(v.data());
      add_knot_prior(problem, blocks, in.prior_w);
    }
  }
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(max_iter), &problem, &sum);
  AccSolve s;
  s.p = sc.p0 + x;
  if (drift) s.drift = Drift{in.tau, d};
  take_summary(sum, s);
  bool finite = true;
  for (const auto& v : d) finite = finite && v.allFinite();
  s.ok = sum.IsSolutionUsable() && s.p.allFinite() && finite && std::isfinite(s.final_cost) &&
         (s.p.segment<3>(3).array() > 0).all();
  if (s.ok) to_mean_bias(in, s);
  return s;
}

std::vector<std::size_t> reject_acc_outliers(AccInput& in, AccSolve& s, double g, const MultiPoseOptions& opt,
                                             std::size_t n_poses) {
  // Poses whose weighted residual exceeds outlier_sigma robust sigmas; re-solved without them.
  AccOutliers problem(in, s, g, opt.max_iterations);
  OutlierRule rule;
  rule.sigma = opt.outlier_sigma;
  rule.max_total = static_cast<std::size_t>(opt.max_outlier_fraction * static_cast<double>(n_poses));
  rule.min_kept = opt.min_intervals;
  return reject_outliers(problem, rule);
}

// With a drifting bias (p_b = mean bias, dr relative to it): perturbations x of p (x_b moves every knot) and
// delta_k of knots 1..m; the covariance over all of them (Ceres, dense SVD) is mapped to that of p with b the mean.
Uncertainty acc_uncertainty(const AccInput& in, double g, const Vec9& p, const Drift& dr, double& sigma2_out) {
  if (!dr.on()) return acc_uncertainty_constant(in, g, p, sigma2_out);
  const Scaling sc = acc_scaling(p, g);
  const Eigen::Vector3d ds = sc.s.segment<3>(6);
  const std::size_t m = dr.tau.size() - 1;
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  std::vector<Eigen::Vector3d> delta(m + 1, Eigen::Vector3d::Zero());
  problem.AddParameterBlock(x.data(), 9);
  for (std::size_t k = 1; k <= m; ++k) problem.AddParameterBlock(delta[k].data(), 3);
  double ss = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    dr.locate(in.t[i], j, f);
    AccDriftResidual r{debiased(in, i, dr), in.weight[i], g, f, ds, &sc};
    double ri = 0;
    r.eval<double>(x.data(), j == 0 ? nullptr : delta[j].data(), delta[j + 1].data(), &ri);
    ss += ri * ri;
    if (j == 0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3>(new AccDriftResidual(r)),
                               nullptr, x.data(), delta[1].data());
    else
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3, 3>(new AccDriftResidual(r)),
                               nullptr, x.data(), delta[j].data(), delta[j + 1].data());
  }
  if (in.prior()) {
    // The prior's residuals are pseudo-observations of the knot differences: their cost counts in sigma^2 and they
    // add as many rows as the knots add unknowns (dof = poses - 9).
    std::vector<double*> blocks;
    blocks.reserve(delta.size());
    for (auto& v : delta) blocks.push_back(v.data());
    const Eigen::Vector3d w = in.prior_w.cwiseProduct(ds);
    add_knot_prior(problem, blocks, w);
    for (std::size_t k = 1; k <= m; ++k) {
      const Eigen::Vector3d dd = (dr.d[k] - dr.d[k - 1]).cwiseProduct(in.prior_w);
      ss += dd.squaredNorm();
    }
  }
  const double n_par = in.prior() ? 9.0 : 9.0 + 3.0 * static_cast<double>(m);
  const double dof = static_cast<double>(in.obs.size()) - n_par;
  sigma2_out = pose_sigma2(dof > 0 ? ss / dof : 0.0, pooled_white_variance(in, p, dr));
  std::vector<std::string> names(kAccNames, kAccNames + 9);
  for (std::size_t k = 1; k <= m; ++k)
    for (const char* a : {"b_x", "b_y", "b_z"}) names.push_back(std::string(a) + "@knot" + std::to_string(k));
  Uncertainty u;
  if (!conditioning(problem, names, u)) return u;
  std::vector<const double*> blocks{x.data()};
  for (std::size_t k = 1; k <= m; ++k) blocks.push_back(delta[k].data());
  Eigen::MatrixXd C;
  if (!block_covariance(problem, blocks, static_cast<Eigen::Index>(names.size()), C, u)) return u;
  map_drift_covariance(C, sc, ds, knot_mean_weights(in.tau, in.t, in.weight), m, sigma2_out, u);
  return with_standard_deviations(u);
}

double acc_noise_ratio(const AccFit& fit, double g, const Eigen::Vector3d& init_var) {
  const Vec9& p = fit.s.p;
  // A still sensor's residual |g| - |T K (a - b)| per sample: the noise along gravity, K^2 var averaged over the
  // axes (the attitudes vary); the pose means weighted by sqrt(n) have the same variance.
  const double sigma2 = p.segment<3>(3).cwiseAbs2().dot(init_var) / 3.0;
  if (!(sigma2 > 0) || fit.in.obs.empty()) return 0;
  double ss = 0;
  for (std::size_t i = 0; i < fit.in.obs.size(); ++i) {
    const double r = fit.in.weight[i] * (g - apply_acc<double>(p.data(), debiased(fit.in, i, fit.s.drift)).norm());
    ss += r * r;
  }
  return std::sqrt(ss / static_cast<double>(fit.in.obs.size()) / sigma2);
}

double relative_uncertainty(const Vec9& p, const Vec9& sd, double g) {
  double s = 0;
  for (int j = 0; j < 3; ++j) {
    s += sd(j) * sd(j);
    s += std::pow(sd(3 + j) / p(3 + j), 2);
    s += std::pow(sd(6 + j) * p(3 + j) / g, 2);
  }
  return std::sqrt(s);
}

AccPoses acc_result(const AccFit& best, const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                    const BiasModel& bm, const MultiPoseOptions& opt, MultiPoseResult& res) {
  res.intervals = best.ivs;
  const std::size_t n_poses = best.ivs.size();
  const Drift& drift = best.s.drift;  // relative to the mean bias best.s.p(6..8)
  AccPoses poses;
  // Mean time of each pose (the drift is linear within a knot interval: b at that time is the pose's mean bias).
  for (const Interval& iv : best.ivs) poses.t_pose.push_back(mean_time(t, iv));
  describe_acc_bias(drift, best.s.p.segment<3>(6), bm, best.in.prior(), best.knot_why, opt, res.acc_bias, res.warnings);
  fill_fit(res.acc, acc_model(best.s.p), best.s, best.rejected, best.u, acc_std);
  if (!best.u.ok) res.warnings.push_back("accelerometer standard deviations unavailable: " + best.u.why);
  res.acc.residuals = acc_residual_stats(best, res.acc.model, poses.t_pose, acc, opt);
  if (!best.rejected.empty())
    res.warnings.push_back("accelerometer: rejected " + std::to_string(best.rejected.size()) +
                           " outlier pose(s) (residual > " + fmt("%.3g", opt.outlier_sigma) +
                           " robust sigma): " + interval_list(best.rejected));
  // Gravity directions (calibrated acc mean over each whole interval, with the bias b(t) of each sample).
  poses.u.resize(n_poses);
  for (std::size_t s = 0; s < n_poses; ++s) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (std::size_t j = best.ivs[s].start; j <= best.ivs[s].end; ++j)
      m += res.acc.model.apply(drift.on() ? Eigen::Vector3d(acc[j] - drift.at(t[j])) : acc[j]);
    poses.u[s] = m.normalized();
  }
  std::size_t distinct = 0;
  const std::string groups = similar_poses(poses.u, 5.0, distinct);
  if (!groups.empty()) res.notes.push_back("poses within 5 deg of each other (add little information): " + groups);
  if (best.u.condition > 1e3 || distinct < 9)
    res.warnings.push_back(
        fmt("accelerometer poses excite the parameters poorly (condition number %.3g, ", best.u.condition) +
        std::to_string(distinct) + " distinct attitudes); weakest combination: " + best.u.weakest +
        ". Add attitudes with each axis up and down and tilted in between");
  return poses;
}

}  // namespace imurt::methods::detail

namespace imurt::methods {

Expected<corrector::TriadModel> ellipsoid_initial_guess(const std::vector<Eigen::Vector3d>& means, double gravity) {
  if (means.size() < 10) {
    return fail("the ellipsoid fit needs at least 10 static poses, got " + std::to_string(means.size()));
  }
  // Normalise so that the design is well conditioned whatever the units (counts near 33000 or m/s^2).
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
  for (const auto& m : means) c0 += m;
  c0 /= static_cast<double>(means.size());
  double s0 = 0;
  for (const auto& m : means) s0 += (m - c0).squaredNorm();
  s0 = std::sqrt(s0 / static_cast<double>(means.size()));
  if (!(s0 > 0)) {
    return fail("all static poses have the same mean: the sensor was never turned");
  }
  Eigen::MatrixXd A(static_cast<Eigen::Index>(means.size()), 10);
  for (std::size_t i = 0; i < means.size(); ++i) {
    const Eigen::Vector3d x = (means[i] - c0) / s0;
    A.row(static_cast<Eigen::Index>(i)) << x(0) * x(0), x(1) * x(1), x(2) * x(2), 2 * x(0) * x(1), 2 * x(0) * x(2),
        2 * x(1) * x(2), x(0), x(1), x(2), 1.0;
  }
  // Algebraic fit x^T Q x + v^T x + c = 0 with |theta| = 1: the right singular vector of the smallest singular value.
  detail::SvdX svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(8) > 1e-9 * sv(0))) {
    return fail(
        detail::fmt("the static poses do not span an ellipsoid (design condition %.3g): turn the sensor to more varied "
                    "attitudes, including each axis up and down",
                    sv(8) > 0 ? sv(0) / sv(8) : INFINITY));
  }
  const Eigen::VectorXd th = svd.matrixV().col(9);
  Eigen::Matrix3d Q;
  Q << th(0), th(3), th(4), th(3), th(1), th(5), th(4), th(5), th(2);
  const Eigen::Vector3d v = th.segment<3>(6);
  const Eigen::Vector3d xb = -0.5 * Q.fullPivLu().solve(v);
  // (x - xb)^T Q (x - xb) = xb^T Q xb - c = D; the sign of theta is arbitrary, so Q / D is what must be definite.
  const double D = xb.dot(Q * xb) - th(9);
  if (!(std::abs(D) > 0) || !xb.allFinite()) {
    return fail("the ellipsoid fit is degenerate (not a closed surface)");
  }
  const Eigen::Matrix3d Qm = Q * (gravity * gravity / (D * s0 * s0));
  Eigen::LLT<Eigen::Matrix3d> llt(Qm);
  if (llt.info() != Eigen::Success) {
    return fail("the ellipsoid fit is not positive definite (poses too few or too clustered)");
  }
  const Eigen::Matrix3d U = llt.matrixU();  // Qm = U^T U, U upper triangular: U = T K
  corrector::TriadModel m;
  m.K = U.diagonal();
  m.T = U * m.K.cwiseInverse().asDiagonal();
  m.b = c0 + s0 * xb;
  if (!m.T.allFinite() || !m.K.allFinite() || !m.b.allFinite()) {
    return fail("the ellipsoid fit produced non-finite values");
  }
  return m;
}

}  // namespace imurt::methods
