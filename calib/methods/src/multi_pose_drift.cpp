// Multi-pose calibration: the accelerometer bias model (choice, knots, knot prior, the fitted drift).
#include "multi_pose_drift.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "multi_pose_residuals.hpp"

namespace imurt::methods {

Eigen::Vector3d AccBiasDrift::drift_at(double t_s, const Eigen::Vector3d& b) const {
  if (!modelled || knot_t_s.size() < 2 || knot_b.size() != knot_t_s.size()) return Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> d;
  for (const auto& kb : knot_b) d.emplace_back(kb - b);
  return detail::Drift{knot_t_s, d}.at(t_s);
}

namespace detail {

Status choose_bias_model(const MultiPoseOptions& opt, double span, BiasModel& bm, std::string& how) {
  const bool ref = opt.reference_mode;
  if (opt.acc_bias_knot_s && !(std::isfinite(*opt.acc_bias_knot_s) && *opt.acc_bias_knot_s >= 0))
    return fail(fmt("acc bias knot spacing must be >= 0 s (0: constant bias), got %g", *opt.acc_bias_knot_s));
  if (!(std::isfinite(opt.acc_bias_rw) && opt.acc_bias_rw >= 0))
    return fail(
        fmt("acc bias random walk must be >= 0 m/s^2/sqrt(s) (0: no prior on the knots), got %g", opt.acc_bias_rw));
  if (ref && opt.acc_bias_rw > 0)
    return fail(
        "reference mode reproduces imu_tk, whose accelerometer bias is constant: the bias random-walk prior "
        "(acc bias rw) is for the default mode only");
  bm.rw_prior = !ref && opt.acc_bias_rw > 0;
  if (ref) {
    if (opt.acc_bias_knot_s && *opt.acc_bias_knot_s > 0)
      return fail(
          "reference mode reproduces imu_tk, whose accelerometer bias is constant: the bias drift model "
          "(acc bias knots) is for the default mode only");
  } else if (opt.acc_bias_knot_s) {
    bm.knot_req = *opt.acc_bias_knot_s;
    how = bm.knot_req > 0 ? fmt("drifting bias, knots every %.4g s requested", bm.knot_req)
                          : std::string("constant bias requested");
  } else {
    bm.knot_auto = true;
    const double auto_knot = bm.rw_prior ? kAutoKnotPriorS : kAutoKnotS;
    bm.knot_req = span >= kAutoDriftMinRecordS ? auto_knot : 0.0;
    how = bm.knot_req > 0 ? fmt("automatic: record %.0f s >= %.0f s, drifting bias with knots about %.0f s apart", span,
                                kAutoDriftMinRecordS, auto_knot)
                          : fmt("automatic: record %.0f s < %.0f s, constant bias", span, kAutoDriftMinRecordS);
  }
  bm.knot_intervals_req =
      bm.knot_req > 0 ? std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(span / bm.knot_req))) : 0;
  return {};
}

KnotPlan plan_knots(const BiasModel& bm, const MultiPoseOptions& opt, double t0, double t1,
                    const std::vector<double>& t_obs, const std::vector<Eigen::Vector3d>& means,
                    const corrector::TriadModel& guess, const Eigen::Vector3d& init_var) {
  KnotPlan plan;
  if (bm.knot_intervals_req > 0 && bm.rw_prior) {
    // The prior ties every knot to its neighbours: no minimum of poses per interval. Its weight: the white
    // noise of one still sample (per-axis variance of the initial interval, in m/s^2 with the guessed scale)
    // against the random walk over one spacing.
    plan.tau = knot_times(t0, t1, bm.knot_intervals_req);
    const double D = plan.tau[1] - plan.tau[0];
    const Eigen::Vector3d k_guess = guess.K.cwiseAbs();
    // (floored at 1e-6 m/s^2: noise-free synthetic data would leave sparse intervals undetermined)
    const double white = std::max(1e-6, std::sqrt(init_var.cwiseProduct(k_guess.cwiseAbs2()).mean()));
    plan.prior_w = (white / (opt.acc_bias_rw * std::sqrt(D))) * k_guess;
  } else if (bm.knot_intervals_req > 0) {
    // Each knot interval needs poses in varied attitudes (directions from the ellipsoid guess); automatic:
    // widen the spacing until it does; given: keep it or fall back to a constant bias.
    std::vector<Eigen::Vector3d> dirs;
    dirs.reserve(means.size());
    for (const auto& mn : means) dirs.emplace_back(guess.apply(mn).normalized());
    for (std::size_t m = bm.knot_intervals_req; m >= 1; --m) {
      const auto tau = knot_times(t0, t1, m);
      plan.why = knot_check(tau, t_obs, dirs, opt.min_poses_per_knot_interval);
      if (plan.why.empty()) {
        plan.tau = tau;
        break;
      }
      if (!bm.knot_auto) break;
    }
  }
  return plan;
}

std::vector<double> knot_times(double t0, double t1, std::size_t intervals) {
  std::vector<double> tau(intervals + 1);
  for (std::size_t k = 0; k <= intervals; ++k)
    tau[k] = t0 + (t1 - t0) * static_cast<double>(k) / static_cast<double>(intervals);
  return tau;
}

std::string knot_check(const std::vector<double>& tau, const std::vector<double>& t_pose,
                       const std::vector<Eigen::Vector3d>& u, std::size_t min_poses) {
  const Drift knots{tau, {}};
  const std::size_t m = tau.size() - 1;
  std::vector<std::size_t> n(m, 0);
  std::vector<Eigen::Matrix3d> S(m, Eigen::Matrix3d::Zero());
  for (std::size_t i = 0; i < t_pose.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    knots.locate(t_pose[i], j, f);
    ++n[j];
    S[j] += u[i] * u[i].transpose();
  }
  for (std::size_t j = 0; j < m; ++j) {
    const double lmin =
        n[j] ? Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S[j] / static_cast<double>(n[j])).eigenvalues()(0) : 0;
    if (n[j] < min_poses || lmin < 0.03)
      return fmt("knot interval %.0f (t = %.1f .. %.1f s) holds ", static_cast<double>(j), tau[j] - tau[0],
                 tau[j + 1] - tau[0]) +
             std::to_string(n[j]) + " poses" +
             (n[j] >= min_poses ? fmt(" in too similar attitudes (%.3g)", lmin) : "") +
             ", needs >= " + std::to_string(min_poses) + " in attitudes with each axis tilted";
  }
  return {};
}

std::vector<double> knot_mean_weights(const std::vector<double>& tau, const std::vector<double>& t_obs,
                                      const std::vector<double>& weight) {
  std::vector<double> c(tau.size(), 0.0);
  const Drift knots{tau, {}};
  double n = 0;
  for (std::size_t i = 0; i < weight.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    knots.locate(t_obs[i], j, f);
    const double w = weight[i] * weight[i];
    c[j] += w * (1.0 - f);
    c[j + 1] += w * f;
    n += w;
  }
  for (double& v : c) v /= n;
  return c;
}

void add_knot_prior(ceres::Problem& problem, const std::vector<double*>& d, const Eigen::Vector3d& w) {
  for (std::size_t k = 1; k < d.size(); ++k) {
    if (k == 1)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnotPrior, 3, 3>(new KnotPrior{w}), nullptr, d[1]);
    else
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnotPrior, 3, 3, 3>(new KnotPrior{w}), nullptr, d[k - 1],
                               d[k]);
  }
}

void describe_acc_bias(const Drift& drift, const Eigen::Vector3d& b_mean, const BiasModel& bm, bool prior,
                       const std::string& knot_why, const MultiPoseOptions& opt, AccBiasDrift& ab,
                       std::vector<std::string>& warnings) {
  ab.modelled = drift.on();
  if (drift.on()) {
    ab.knot_spacing_s = drift.tau[1] - drift.tau[0];
    ab.knot_t_s = drift.tau;
    for (const auto& d : drift.d) {
      ab.knot_b.emplace_back(b_mean + d);
      ab.max_abs_drift = ab.max_abs_drift.cwiseMax(d.cwiseAbs());
    }
    if (bm.knot_auto && drift.tau.size() - 1 < bm.knot_intervals_req)
      ab.how += fmt("; widened to %.0f s so that every knot interval holds enough varied poses", ab.knot_spacing_s);
    if (prior)
      ab.how += fmt("; random-walk prior on the knots (K %.3g m/s^2/sqrt(s), 1 sigma %.3g m/s^2 per spacing)",
                    opt.acc_bias_rw, opt.acc_bias_rw * std::sqrt(ab.knot_spacing_s));
  } else if (bm.knot_intervals_req > 0) {
    ab.how += "; fell back to a constant bias: " + knot_why;
    warnings.push_back("accelerometer bias drift not modelled (constant bias fitted): " + knot_why +
                       (bm.knot_auto ? "" : "; give a larger --acc-bias-knots spacing or record more poses"));
  }
}

}  // namespace detail

}  // namespace imurt::methods
