// Six-position (six-face) accelerometer calibration and rate-table gyroscope calibration (calibration-notes.md s. 2).
// Model: raw l = b + M a + n with M = (T K)^-1. Unknowns: the full 3x3 M and b (12), solved by linear least squares
// over every sample of every segment: l_r = b_r + M_r . a, one 4-unknown problem per output row r, exact in closed
// form. The result is returned as T K = M^-1 with T unit diagonal: K_j = (M^-1)_jj, T = M^-1 K^-1. T is then a full
// unit-diagonal matrix (scale on K, cross-axis coupling off T's diagonal), in the frame defined by the faces.
// Units: raw in the recording's units; a in m/s^2 (acc, |a| = local |g|) or rad/s (gyro, the table's rates).
// Not real-time code.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/methods/static_detector.hpp"

namespace imurt::methods {

/// A static (acc) or constant-rate (gyro) segment with its known true input vector.
struct KnownSegment {
  Interval interval;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();  ///< m/s^2 or rad/s, sensor frame
  std::string label;                                ///< "+x", "-z", "rest", ...
};

struct LinearFitResult {
  Status status;                ///< why it failed (missing faces, singular design, ...)
  corrector::TriadModel model;  ///< a = T K (raw - b)
  calib_file::TriadStd std;     ///< 1-sigma, from the least-squares covariance propagated to T, K, b
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();  ///< raw = b + M a
  Eigen::Matrix3d M_std = Eigen::Matrix3d::Zero();
  calib_file::ResidualStats residuals;  ///< per-sample residual |l - b - M a|, raw units; per segment RMS
  double condition_number = 0;          ///< of the (column-scaled) design matrix [1 a^T]
  std::vector<KnownSegment> segments;
  std::vector<std::string> warnings;
};

/// Least-squares fit of raw = b + M truth over all samples of the segments (at least 4 non-coplanar truths).
LinearFitResult fit_linear_triad(const std::vector<Eigen::Vector3d>& raw, const std::vector<KnownSegment>& segments);

struct SixFaceOptions {
  double gravity = 9.80665;  ///< local |g|, m/s^2; default: standard gravity (set your site's value)
  int window = 101;          ///< static detector window, samples
  std::size_t min_segment_samples = 100;
  int k_min = 2, k_max = 10;  ///< threshold = k * noise floor of the window statistic, first k finding all faces
};

/// Six-face accelerometer calibration from a recording: finds the static segments (window statistic below k times
/// its data-derived noise floor), assigns each to a face (+x up, -x up, ...) from where its mean lies in the range
/// spanned by all segment means (assumes positive scale factors), then fits. Every face must appear at least once.
LinearFitResult calibrate_six_face(const std::vector<Eigen::Vector3d>& acc, const SixFaceOptions& opt = {});

struct RateTableOptions {
  Eigen::Vector3d rates = Eigen::Vector3d::Constant(1.0);  ///< table rate magnitude per axis, rad/s
  int window = 101;
  std::size_t min_segment_samples = 100;
  int k_min = 2, k_max = 10;
  bool use_rest = true;  ///< include the segments at rest (true rate 0; Earth rate neglected) in the fit
};

/// Rate-table gyroscope calibration: constant-rate segments (low variance of the gyro), each assigned to +-axis spin
/// or rest; the sense comes from the sign of the reading (positive scale factors). Each axis must be spun both ways.
LinearFitResult calibrate_rate_table(const std::vector<Eigen::Vector3d>& gyr, const RateTableOptions& opt = {});

/// Converts M (raw = b + M a) to T K = M^-1 with T unit diagonal. nullopt when M is singular or a diagonal of M^-1 is
/// 0.
std::optional<corrector::TriadModel> model_from_m(const Eigen::Matrix3d& M, const Eigen::Vector3d& b);

}  // namespace imurt::methods
