// CalibrationFile (calib_file.hpp, docs/formats.md) from the results of the calibration methods, so every front end
// (imurt calib six-face / multi-pose, imurt calib capture) writes the same fields, units and setting names.
// Not real-time code (allocates).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/methods/multi_pose.hpp"
#include "imurt/methods/six_face.hpp"

namespace imurt::methods {

/// What the method results do not know: the input's units, the device, the date and the front end's own settings.
struct FileContext {
  /// Raw input in sensor counts of an unknown scale (imu_tk recordings): raw_unit "count". Otherwise SI as decoded
  /// from the wire (m/s^2, rad/s). Per triad: six-face may read the two triads from files of different formats.
  bool acc_raw_counts = false;
  bool gyr_raw_counts = false;
  DeviceIdentity device;
  std::string date;  ///< ISO 8601 UTC; empty: now
  /// Appended after the method's settings, in order (sources, capture settings, ...).
  std::vector<std::pair<std::string, std::string>> settings;
};

/// One triad as stored: model, units (from `gyro` and `raw_counts`), std devs, residuals, and the condition number
/// when it is finite and positive (0 means "not computed" in the method results).
calib_file::TriadCalibration to_triad_calibration(const corrector::TriadModel& model,
                                                  const calib_file::TriadStd& std_dev,
                                                  const calib_file::ResidualStats& residuals, double condition_number,
                                                  bool gyro, bool raw_counts);

/// Multi-pose: method "multi-pose" (or "multi-pose (imu_tk reference mode)"), both triads, the result's warnings;
/// settings gravity_mps2, reference_mode, window_samples, threshold_k (chosen), static_intervals, init_static_s (the
/// initial static interval used, from t_s), in default mode acc_bias_knots (auto, 0 or the requested spacing, s) and
/// acc_bias_knot_spacing_s (as fitted, 0: constant bias), then ctx.settings. Meant for a successful result (r.status).
calib_file::CalibrationFile to_calibration_file(const MultiPoseResult& r, const MultiPoseOptions& opt,
                                                const std::vector<double>& t_s, const FileContext& ctx);

/// Six-face accelerometer and/or rate-table gyroscope (nullptr: that triad was not calibrated, identity in the file):
/// method "six-face"; warnings prefixed "accelerometer: " / "gyroscope: "; settings gravity_mps2 and window_samples
/// (with acc), table_rates_radps (with gyr; window_samples from the rate table when there is no acc), then
/// ctx.settings. Meant for successful fits (ok).
calib_file::CalibrationFile to_calibration_file(const LinearFitResult* acc, const SixFaceOptions& acc_opt,
                                                const LinearFitResult* gyr, const RateTableOptions& gyr_opt,
                                                const FileContext& ctx);

/// "%.9g": the text of a number in the settings.
std::string setting_number(double v);

}  // namespace imurt::methods
