// Multi-pose calibration without external equipment (Tedaldi, Pretto, Menegatti, ICRA 2014; imu_tk), with
// calibration-notes.md section 3 as the specification.
//   acc:  T upper triangular [[1,-a_yz,a_zy],[0,1,-a_zx],[0,0,1]], K, b; residual |g| - |T K (a - b)| over static
//         intervals; Levenberg-Marquardt (Ceres) for every threshold k = 2..10 of the static detector.
//   gyro: T full [[1,-g_yz,g_zy],[g_xz,1,-g_zx],[-g_xy,g_yx,1]], K; bias = mean over the initial static interval;
//         residual R^T u_i - u_{i+1} with R the RK4-integrated rotation between static intervals i and i+1 and u the
//         normalised mean of the calibrated acc over each interval.
// Two modes:
//   reference_mode: imu_tk exactly (first 100 samples of each interval, per-sample residuals, selection by lowest
//                   final cost, the user's initial guess, bias over the time-based initial interval).
//   default:        interval means weighted by their sample count; initial acc T K, b from a closed-form ellipsoid
//                   fit, initial gyro scale from a 1-D search; outlier poses rejected; threshold chosen by the
//                   smallest parameter uncertainty; std devs from ceres::Covariance; condition number warnings;
//                   optionally (automatic for long records) a drifting acc bias b(t), piecewise linear in time: each
//                   pose mean is compared with |g| after removing b at the pose's mean time; the reported b is
//                   the mean of b(t) over the poses' still samples, and the gyro's gravity directions use b(t).
// Units: acc raw in, m/s^2 out (|g| local gravity); gyro raw in, rad/s out. Time in seconds. Not real-time code.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/methods/static_detector.hpp"

namespace imurt::methods {

struct MultiPoseOptions {
  double gravity = 9.80665;                ///< local |g|, m/s^2. Default: standard gravity; set your site's value
  bool reference_mode = false;             ///< reproduce imu_tk exactly (see the header comment)
  std::optional<double> init_static_s;     ///< initial static duration, s. Unset: 30 s (reference) / detected (default)
  int window = 101;                        ///< static detector window, samples (odd)
  std::size_t min_interval_samples = 100;  ///< intervals shorter than this are dropped; reference: samples used each
  std::size_t min_intervals = 12;          ///< a threshold yielding fewer intervals is skipped
  int k_min = 2, k_max = 10;               ///< threshold multipliers tried
  corrector::TriadModel acc_guess;         ///< reference mode: the user's initial guess (e.g. b = 32768)
  corrector::TriadModel gyr_guess;         ///< reference mode: the user's initial guess (e.g. K = 1/6258)
  double gyro_dt = 0;                 ///< > 0: fixed integration step, s (imu_tk's setGyroDataPeriod); else timestamps
  double outlier_sigma = 5.0;         ///< default mode: reject poses whose residual exceeds this many robust sigmas
  double max_outlier_fraction = 0.2;  ///< default mode: never reject more than this fraction of poses
  int max_iterations = 100;           ///< LM iterations per solve
  /// Default mode: accelerometer bias model. 0: constant b (as imu_tk). > 0: b(t) piecewise linear in time with
  /// knots about this many seconds apart over the record (equal spacing span / round(span / S)); when a knot
  /// interval holds too few poses in varied attitudes, a constant bias is fitted instead, with a warning. Unset:
  /// automatic, constant for records shorter than kAutoDriftMinRecordS, else knots about kAutoKnotS apart, widened
  /// until every interval holds enough poses (with acc_bias_rw > 0: kAutoKnotPriorS apart, no widening). Reference
  /// mode ignores an unset value and rejects a value > 0.
  std::optional<double> acc_bias_knot_s;
  std::size_t min_poses_per_knot_interval = 6;  ///< drift model: poses (in varied attitudes) each knot interval needs
  /// Drift model: bias random walk K of the accelerometer, m/s^2/sqrt(s) (= m/s^3/sqrt(Hz), the unit `imurt allan`
  /// reports; IG1 ~2e-4). > 0 adds a random-walk prior on the knots: each difference of consecutive knot values is
  /// N(0, K^2 D) per axis (D the knot spacing), weighted against the pose residuals with the white noise of the
  /// initial still interval; every knot interval then needs no minimum of poses (the prior ties it to its
  /// neighbours). With a constant bias it enters the covariance only: the walk's correlation between the poses
  /// (docs/calibration.md, "Honest sigmas"); the estimates do not change. 0: off (the knots are free).
  double acc_bias_rw = 0;
  /// Residuals this many times above the sensor's white noise (TriadFit::noise_ratio) fail the calibration (reference
  /// mode: a warning and an untrusted result). docs/calibration.md, "When a calibration fails".
  /// Residuals whose RMS is below kAccResidualFloor (m/s^2, pose means) / kGyroResidualFloor (unit gravity vector over
  /// a rotation, ~0.06 deg) pass whatever the ratio: too small to matter for any real sensor (noise-free synthetic
  /// data has a white noise of ~0 and a ratio of 1e4 on rounding alone).
  double max_noise_ratio = 10.0;
  /// Called with the stage being worked on ("accelerometer: threshold k = 3 (2..10)", "gyroscope"), for a progress
  /// line on a terminal; may be empty.
  std::function<void(const std::string&)> progress;
};

/// Ceres logs through glog, which writes its warnings and errors to stderr unless told otherwise (rank-deficient
/// Jacobians, residual blocks that evaluate to NaN). Every failure the solver meets is reported by the result
/// (MultiPoseResult::status, warnings), so by default the log is off; verbose: glog's warnings and errors and Ceres'
/// per-iteration lines go to stderr (`imurt calib multi-pose --verbose`). Process-wide (glog's flags are).
void set_solver_log(bool verbose);

inline constexpr double kAccResidualFloor = 5e-3;   // m/s^2 (0.5 mg)
inline constexpr double kGyroResidualFloor = 1e-3;  // unit gravity vector (~0.06 deg)

/// Automatic acc bias drift model, from the measurements in docs/calibration.md ("Accuracy"; IG1 noise, random
/// attitudes): the bias random walk (K ~ 2e-4 m/s^2/sqrt(s)) moves the bias by about K sqrt(T/6) around its mean
/// over a record of T s, and a constant-bias fit leaks that into T and K. Up to ~15 min the white noise dominates
/// and the extra knots only cost precision (300 s: 2.3e-4 constant vs 3.2e-4 drifting, RMS of the 6 T/K errors;
/// 14 min: 1.3e-4 vs 1.3-1.5e-4); from ~30 min on the drift model wins (34 min: 1.6e-4 vs 0.9e-4; 107 min: 1.2e-4
/// vs 0.5e-4). Knots 300 s apart were best or equal among 180-600 s: they leave K sqrt(D/6) ~ 1.4e-3 m/s^2
/// unmodelled while each interval keeps enough poses to separate bias from scale.
inline constexpr double kAutoDriftMinRecordS = 1200.0;
inline constexpr double kAutoKnotS = 300.0;
/// Automatic knot spacing with the random-walk prior (acc_bias_rw > 0), which needs no minimum of poses per interval:
/// 120 s (105-min protocol, 50 seeds: RMS of the 6 T/K errors 5.3e-5 vs 5.5e-5 at 300 s and 5.2e-5 at 60 s, whose
/// 3x more parameters cost 3x the CPU; without the prior, 300 s: 5.85e-5).
inline constexpr double kAutoKnotPriorS = 120.0;

/// The accelerometer bias over the record as fitted: b(t) = b + drift(t), piecewise linear between knots. The
/// model's b (what the constant-b corrector applies) is the mean of b(t) over the still samples of the poses used.
struct AccBiasDrift {
  bool modelled = false;                ///< false: constant b fitted (no knots)
  double knot_spacing_s = 0;            ///< spacing actually used (0: constant)
  std::string how;                      ///< how the model was chosen (automatic, given, fallback and why)
  std::vector<double> knot_t_s;         ///< knot times, s (the record's time base)
  std::vector<Eigen::Vector3d> knot_b;  ///< b(t) at the knots, raw units
  Eigen::Vector3d max_abs_drift = Eigen::Vector3d::Zero();  ///< max over the record of |b(t) - b| per axis, raw units
  /// b(t) - b at time t (s), linear between knots, constant outside; zero when not modelled.
  [[nodiscard]] Eigen::Vector3d drift_at(double t_s, const Eigen::Vector3d& b) const;
};

/// One static-detector threshold tried for the accelerometer.
struct ThresholdTrial {
  int k = 0;
  double threshold = 0;       ///< variance norm, raw units^2
  std::size_t runs = 0;       ///< runs below threshold (any length)
  std::size_t intervals = 0;  ///< runs kept (>= min_interval_samples)
  bool solved = false;
  double final_cost = 0;  ///< 0.5 sum r^2 of the solve
  double score = 0;       ///< selection score (reference: final cost; default: relative uncertainty)
  std::string note;       ///< why skipped / how it ended
};

/// Result of one triad's nonlinear fit.
struct TriadFit {
  bool solved = false;
  corrector::TriadModel model;
  calib_file::TriadStd std;             ///< 1-sigma from ceres::Covariance scaled by the residual variance
  calib_file::ResidualStats residuals;  ///< per pose (acc) / per pose pair (gyro)
  double condition_number = 0;          ///< of the column-scaled Jacobian at the solution
  std::string weakest_direction;        ///< parameter combination of the smallest singular value, readable
  int iterations = 0;
  double initial_cost = 0;
  std::vector<std::size_t> rejected;  ///< indices of rejected poses (acc) or pose pairs (gyro)
  std::string termination;            ///< Ceres' termination message
  bool converged = false;             ///< the solver met its tolerance (not stopped by the iteration limit)
  /// RMS of the residuals over what the sensor's white noise (measured over the initial still interval) explains:
  /// about 1 for a model that fits; far above (MultiPoseOptions::max_noise_ratio) the model does not fit the data.
  double noise_ratio = 0;
};

struct MultiPoseResult {
  /// What failed and why (never a NaN result); the diagnostics below are filled as far as the method got.
  Status status;
  Interval init_interval;         ///< initial static interval used (noise level, gyro bias)
  double init_variance_norm = 0;  ///< |per-axis variance| over it (the threshold unit)
  std::vector<ThresholdTrial> trials;
  int chosen_k = 0;
  std::vector<Interval> intervals;  ///< static intervals of the chosen threshold
  TriadFit acc, gyr;
  AccBiasDrift acc_bias;  ///< acc bias over time (acc.model.b is its mean; std of that mean in acc.std.b)
  std::vector<std::string> warnings;
  /// Reference mode: why the result is written but not to be trusted (a solver that did not converge, residuals far
  /// above the noise; also in warnings): the command writes its files and exits 1. Default mode fails instead.
  std::string untrusted;
  std::uint64_t time_repeats = 0;  ///< samples whose time repeats the previous one (accepted, rule 8)
  std::vector<std::string> notes;  ///< informational lines for the report (initial guesses, ...)
  double seconds = 0;              ///< wall time of the calibration
  double cpu_seconds = 0;          ///< CPU time of the calibrating thread (independent of machine load)
};

/// Runs the multi-pose calibration over a recording (acc and gyro sampled together, t in seconds, raw units).
MultiPoseResult calibrate_multi_pose(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& acc,
                                     const std::vector<Eigen::Vector3d>& gyr, const MultiPoseOptions& opt = {});

/// Human-readable report (per-threshold interval counts, chosen k, cost, parameters with std devs, residuals,
/// warnings).
std::string format_report(const MultiPoseResult& r, const MultiPoseOptions& opt);

/// Closed-form initial accelerometer model from static-interval means: fits the quadric (m - b)^T Q (m - b) = |g|^2,
/// then T K = chol(Q) (upper triangular, positive diagonal). Fails, saying why, when Q is not positive definite.
[[nodiscard]] Expected<corrector::TriadModel> ellipsoid_initial_guess(const std::vector<Eigen::Vector3d>& means,
                                                                      double gravity);

/// Rotation from integrating body rates w (rad/s) over samples [first, last] with imu_tk's quaternion RK4 (k1 at w_i,
/// k2 and k3 at (w_i + w_{i+1}) / 2, k4 at w_{i+1}, renormalised every step); dt from t_s, or fixed_dt when > 0.
/// R maps vectors in the final body frame to the initial one.
Eigen::Matrix3d integrate_rotation(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& w,
                                   std::size_t first, std::size_t last, double fixed_dt = 0);

/// T matrices from the 3 (acc) / 6 (gyro) misalignment parameters in imu_tk's order.
Eigen::Matrix3d acc_T(double yz, double zy, double zx);
Eigen::Matrix3d gyr_T(double yz, double zy, double zx, double xz, double xy, double yx);

}  // namespace imurt::methods
