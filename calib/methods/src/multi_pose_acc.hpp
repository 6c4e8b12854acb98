// Multi-pose calibration, private: the accelerometer stage. Residual |g| - |T K (a - b(t))| over static poses
// (samples in reference mode, interval means otherwise), solved by Levenberg-Marquardt for each threshold of the
// static detector; outlier poses rejected; uncertainty from the scaled problem.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "multi_pose_detail.hpp"
#include "multi_pose_drift.hpp"

namespace imurt::methods::detail {

struct AccInput {
  std::vector<Eigen::Vector3d> obs;  // samples or means
  std::vector<double> weight;        // per obs
  std::vector<std::size_t> pose;     // pose index of each obs
  std::vector<double> t;             // default mode: mean time of each obs, s
  std::vector<double> tau;           // bias knots (>= 2: drifting bias fitted; else constant)
  // Default mode: scatter of each obs' interval, sum over its samples of (a - mean)(a - mean)^T, raw units^2 (the
  // white noise of the pose means, measured; see pooled_white_variance).
  std::vector<Eigen::Matrix3d> scatter;
  std::vector<double> scatter_dof;  // samples - 1 of each obs' interval
  std::vector<double> span;         // default mode: duration of each obs' interval, s
  double t0 = 0;                    // start of the record, s (the random walk's origin)
  double rw = 0;                    // acc bias random walk K given by the user, m/s^2/sqrt(s) (0: not known)
  // Random-walk prior on the knots (drifting bias only): weight of a knot difference, raw units -> residual units,
  // per axis (sigma_white K_a / (K_rw sqrt(D))); zero: no prior.
  Eigen::Vector3d prior_w = Eigen::Vector3d::Zero();
  [[nodiscard]] bool prior() const { return tau.size() >= 2 && (prior_w.array() > 0).all(); }
};

struct AccSolve : SolveSummary {
  Drift drift;  // b(t) = p_b + drift.at(t) (off unless the input has knots)
};

/// Mean of t over the interval's samples.
double mean_time(const std::vector<double>& t, const Interval& iv);

/// Observation i with the fitted drift removed (the bias in p then applies).
Eigen::Vector3d debiased(const AccInput& in, std::size_t i, const Drift& dr);

/// Levenberg-Marquardt from p_init (drifting bias: knot values from `warm` when given); the solution's bias is the
/// mean of b(t) over the observations, the drift relative to it.
AccSolve solve_acc(const AccInput& in, double g, const Vec9& p_init, int max_iter, const Drift* warm = nullptr);

/// Default mode: rejects outlier poses of a solved fit (shrinking `in`, re-solving into s); their pose indices.
std::vector<std::size_t> reject_acc_outliers(AccInput& in, AccSolve& s, double g, const MultiPoseOptions& opt,
                                             std::size_t n_poses);

/// Uncertainty of a solution p with drift dr (constant bias when off); sigma2_out: the residual variance.
Uncertainty acc_uncertainty(const AccInput& in, double g, const Vec9& p, const Drift& dr, double& sigma2_out);

/// Relative uncertainty used to choose the threshold in default mode (dimensionless).
double relative_uncertainty(const Vec9& p, const Vec9& sd, double g);

/// The accelerometer fit of one threshold.
struct AccFit {
  int rank = 1;          // 0: the requested bias model; 1: a fallback to constant bias
  std::string knot_why;  // why the requested drift model is not used
  double score = std::numeric_limits<double>::infinity();
  Uncertainty u;
  AccSolve s;
  AccInput in;
  std::vector<std::size_t> rejected;
  std::vector<Interval> ivs;
};

/// What the gyroscope stage takes from the accelerometer's poses.
struct AccPoses {
  std::vector<double> t_pose;      // mean time of each pose
  std::vector<Eigen::Vector3d> u;  // gravity direction of each pose (calibrated acc over the whole interval)
};

/// RMS of the fit's weighted residuals over the white noise of a still sensor along gravity (per sample, from
/// init_var, the initial still interval's per-axis variance, raw units^2): ~1 for a model that fits.
double acc_noise_ratio(const AccFit& fit, double g, const Eigen::Vector3d& init_var);

/// The chosen fit into res (intervals, acc, acc_bias, warnings, notes); the poses' times and gravity directions.
AccPoses acc_result(const AccFit& best, const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                    const BiasModel& bm, const MultiPoseOptions& opt, MultiPoseResult& res);

}  // namespace imurt::methods::detail
