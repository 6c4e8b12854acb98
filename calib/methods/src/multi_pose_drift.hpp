// Multi-pose calibration, private: the accelerometer bias model. Constant, or drifting: b(t) piecewise linear in
// time between knots, optionally with a random-walk prior on consecutive knots.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "multi_pose_detail.hpp"

namespace imurt::methods::detail {

// Piecewise-linear acc bias offset d(t) relative to the bias in p (p(6..8) = b at the first knot during the fit).
struct Drift {
  std::vector<double> tau;         // knot times; fewer than 2: constant bias
  std::vector<Eigen::Vector3d> d;  // offset at each knot (d[0] = 0 during the fit); empty: zero
  [[nodiscard]] bool on() const { return tau.size() >= 2; }
  // Segment j (knots j, j+1) holding t and the fraction f in [0, 1] along it.
  void locate(double t, std::size_t& j, double& f) const {
    const std::size_t m = tau.size() - 1;
    j = 0;
    while (j + 1 < m && t >= tau[j + 1]) ++j;
    f = std::clamp((t - tau[j]) / (tau[j + 1] - tau[j]), 0.0, 1.0);
  }
  [[nodiscard]] Eigen::Vector3d at(double t) const {
    if (!on() || d.size() != tau.size()) return Eigen::Vector3d::Zero();
    std::size_t j = 0;
    double f = 0;
    locate(t, j, f);
    return (1.0 - f) * d[j] + f * d[j + 1];
  }
};

/// The bias model asked for by the options and the record's span (before any threshold is tried).
struct BiasModel {
  double knot_req = 0;                 // requested knot spacing, s (0: constant bias)
  bool knot_auto = false;              // chosen automatically (widened as needed) rather than given
  bool rw_prior = false;               // random-walk prior on the knots
  std::size_t knot_intervals_req = 0;  // knot intervals over the record at knot_req (0: constant bias)
};

/// Chooses the bias model; `how` says how (automatic, given). Fails when the options are refused.
[[nodiscard]] Status choose_bias_model(const MultiPoseOptions& opt, double span, BiasModel& bm, std::string& how);

/// Knots of one threshold's fit.
struct KnotPlan {
  std::vector<double> tau;                            // fewer than 2: constant bias
  Eigen::Vector3d prior_w = Eigen::Vector3d::Zero();  // random-walk prior weight per axis (zero: none)
  std::string why;                                    // why the requested drift model is not used
};

/// Places the knots over [t0, t1] for pose mean times t_obs, pose means `means`, the initial guess `guess` and the
/// per-axis variance init_var of the initial still interval: with the prior, the requested spacing and the prior's
/// weight; without it, the requested spacing if every knot interval holds enough varied poses, else (automatic)
/// the widest spacing that does, or (given) a constant bias with why.
KnotPlan plan_knots(const BiasModel& bm, const MultiPoseOptions& opt, double t0, double t1,
                    const std::vector<double>& t_obs, const std::vector<Eigen::Vector3d>& means,
                    const corrector::TriadModel& guess, const Eigen::Vector3d& init_var);

/// Knot times for spacing S over [t0, t1]: round(span / S) equal intervals (at least 1).
std::vector<double> knot_times(double t0, double t1, std::size_t intervals);

/// Empty when every knot interval holds >= min_poses poses whose gravity directions u span all three axes (smallest
/// eigenvalue of the mean u u^T >= 0.03; 1/3 for attitudes spread evenly), else which interval fails and why.
std::string knot_check(const std::vector<double>& tau, const std::vector<double>& t_pose,
                       const std::vector<Eigen::Vector3d>& u, std::size_t min_poses);

/// Weights c_k (sum 1) of the knot values in the mean of b(t) over observations at times t_obs with weights
/// `weight` (weight^2 = sample count).
std::vector<double> knot_mean_weights(const std::vector<double>& tau, const std::vector<double>& t_obs,
                                      const std::vector<double>& weight);

/// Adds the prior's residual blocks over knots 1..m (d[0] is fixed: the bias in p); d[k] points to knot k's block.
void add_knot_prior(ceres::Problem& problem, const std::vector<double*>& d, const Eigen::Vector3d& w);

/// The fitted bias over the record (b_mean: the mean bias, drift relative to it) into ab, with how the model ended
/// (widened, prior, fallback and why: knot_why); a fallback to a constant bias adds a warning.
void describe_acc_bias(const Drift& drift, const Eigen::Vector3d& b_mean, const BiasModel& bm, bool prior,
                       const std::string& knot_why, const MultiPoseOptions& opt, AccBiasDrift& ab,
                       std::vector<std::string>& warnings);

}  // namespace imurt::methods::detail
