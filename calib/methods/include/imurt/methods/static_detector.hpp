// Static-interval detection over a recording (calibration-notes.md section 3; imu_tk's staticIntervalsDetector).
// Statistic per sample i: Euclidean norm of the per-axis unbiased variance of the samples in the centred window
// [i - h, i + h] (window = 2h + 1, 101 by default). A static interval is a maximal run of centres whose statistic is
// below a threshold. Units: variance in (input units)^2. Not real-time code (allocates); run it on recordings.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

namespace imurt::methods {

/// Closed index range [start, end] of samples.
struct Interval {
  std::size_t start = 0;
  std::size_t end = 0;
  [[nodiscard]] std::size_t size() const noexcept { return end >= start ? end - start + 1 : 0; }
};

/// Unbiased per-axis variance of the samples (zero for fewer than two), in two passes (mean, then squared deviations).
/// The order of the samples does not matter beyond rounding; the same order gives the same bits.
Eigen::Vector3d sample_variance(std::span<const Eigen::Vector3d> samples);
/// The detector's statistic of one window given its samples: norm of sample_variance (what window_variance_norm
/// computes for each centre; a live detector passes its last `window` samples).
double window_statistic(std::span<const Eigen::Vector3d> window);

/// Unbiased per-axis variance of v over [iv.start, iv.end] (zero for fewer than two samples).
Eigen::Vector3d interval_variance(const std::vector<Eigen::Vector3d>& v, const Interval& iv);
/// Mean of v over [iv.start, iv.end].
Eigen::Vector3d interval_mean(const std::vector<Eigen::Vector3d>& v, const Interval& iv);

/// Window statistic for every sample: norm of the per-axis unbiased variance over the centred window of `window`
/// samples (forced odd, at least 11, as imu_tk does). The first and last h = window/2 samples have no full window:
/// their entry is +infinity (never static). Empty when the recording is shorter than the window.
std::vector<double> window_variance_norm(const std::vector<Eigen::Vector3d>& v, int window);

/// Runs of samples whose statistic is below `threshold` (imu_tk's rule: a run starts at the first centre below the
/// threshold and ends at the sample before the first centre at or above it). No minimum length is applied here.
std::vector<Interval> detect_static(const std::vector<double>& statistic, double threshold);

/// Keeps the intervals with at least min_samples samples.
std::vector<Interval> keep_long(const std::vector<Interval>& intervals, std::size_t min_samples);

/// imu_tk's initial interval: samples [0, n) whose time since the first sample is below duration_s.
Interval initial_interval(const std::vector<double>& t_s, double duration_s);

/// Data-derived noise floor of the statistic: its `quantile` (0..1) over the samples with a full window. Static
/// windows dominate a calibration recording, so a low quantile is the statistic of a still sensor.
double statistic_floor(const std::vector<double>& statistic, double quantile = 0.1);

}  // namespace imurt::methods
