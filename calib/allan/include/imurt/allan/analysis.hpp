// Allan analysis end to end: sums -> curve -> fits per axis and per triad, and the output files.
// Batch from a recording: analyze_file() streams it through one AllanAccumulator (memory bounded, one pass).
// Units: whatever the input carries (SI for capture/euroc: gyro rad/s, acc m/s^2; imu_tk: raw counts); parameters are
// continuous-time (N: unit/sqrt(Hz), K: unit/s/sqrt(Hz), B: unit, Q: unit*s, R: unit/s); the discrete forms for the
// record's sample interval dt are sigma_d = N / sqrt(dt) and sigma_bd = K * sqrt(dt).
// Thread-compatible (no shared state).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "imurt/allan/accumulator.hpp"
#include "imurt/allan/curve.hpp"
#include "imurt/allan/fit.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/readers/readers.hpp"

namespace imurt::allan {

/// Motion thresholds (1 s window means against the record's median), from what a still MEMS sensor can do: its gyro
/// bias moves by < 0.1 deg/s over hours (IG1: bias instability ~ 8 deg/h) and any hand or vehicle motion turns at
/// > 5 deg/s; its acc bias moves by < 0.05 m/s^2 (0.3 deg of apparent tilt), a bench does not tilt by 2 deg, and a
/// linear acceleration of 0.5 m/s^2 is motion.
inline constexpr double kMotionGyroRadS = 1.0 * 3.14159265358979323846 / 180.0;  // 1 deg/s
inline constexpr double kMotionTiltDeg = 2.0;
inline constexpr double kMotionAccMps2 = 0.5;

struct AnalysisConfig {
  GridConfig grid;
  FitConfig fit;
  double max_tau_fraction = 0.1;  ///< largest tau reported/fitted, fraction of the record length
};

struct AllanResult {
  std::string source;  ///< input description (file name)
  double dt = 0;       ///< s
  std::uint64_t samples = 0;
  std::uint64_t gaps = 0;  ///< sample intervals > 1.5 nominal (AVAR assumes a gap-free series)
  /// Samples whose time repeats the previous one (a logger printing times coarser than the period): accepted, the
  /// rate is the mean step (docs/reliability.md, rule 8).
  std::uint64_t time_repeats = 0;
  /// Whether the sensor moved (an Allan curve of a moving sensor is not its noise): 1 s windows whose mean departs
  /// from the record's median by more than a still sensor's bias can drift (kMotion* below). SI inputs only.
  struct Motion {
    bool checked = false;            ///< false: counts of unknown scale (imu_tk), not checked
    std::uint64_t windows = 0;       ///< 1 s windows checked
    std::uint64_t moving = 0;        ///< of them, moving
    double first_s = 0, last_s = 0;  ///< first and last moving window, s from the start
    std::string what;                ///< the largest departure, readable ("gyr_z 35.2 deg/s at 12 s")
  } motion;
  bool has_gyr = true, has_acc = true;
  std::string gyr_unit = "rad/s", acc_unit = "m/s^2";  ///< rate units of y
  AllanCurve curve;
  std::array<AxisFit, kAxes> fits{};
  std::array<std::array<ParamEstimate, kTerms>, 2> combined{};  ///< [0] gyro, [1] acc
  std::size_t accumulator_bytes = 0;
  [[nodiscard]] double duration_s() const noexcept { return static_cast<double>(samples) * dt; }
  [[nodiscard]] bool axis_present(int a) const noexcept { return a < 3 ? has_gyr : has_acc; }
};

/// Curve + fits from sums (any thread; allocates).
AllanResult analyze_sums(const AllanSums& sums, double dt, const AnalysisConfig& cfg);

/// Progress callback: samples read so far; return false to cancel.
using Progress = std::function<bool(std::uint64_t samples)>;

/// Reads a recording in one pass (readers.hpp) and analyses it. rate_hz overrides the rate from the timestamps.
/// The error names the file and what was wrong (or the field of cfg.grid outside check_grid()'s ranges).
[[nodiscard]] Expected<AllanResult> analyze_file(const readers::ReadOptions& in, std::optional<double> rate_hz,
                                                 const AnalysisConfig& cfg, const Progress& progress = {});

// Writers. Each error names the file and what failed ("x.yaml: cannot open for writing: No such file or directory").
// Formats in docs/allan.md.
Status write_result_yaml(const std::string& path, const AllanResult& r);
/// Kalibr imu.yaml: continuous-time densities of the triad (combined) values, K where determinable (else the upper
/// bound, flagged in a comment).
Status write_kalibr_yaml(const std::string& path, const AllanResult& r, const std::string& rostopic);
/// imu_utils-style YAML (%YAML:1.0): gyr_n/gyr_w, acc_n/acc_w per axis and avg-axis, continuous-time densities.
Status write_imu_utils_yaml(const std::string& path, const AllanResult& r, const std::string& name);
/// CSV: tau_s, then per present axis adev, lower, upper, clusters, edf.
Status write_curve_csv(const std::string& path, const AllanResult& r);
/// SVG: log-log ADEV per axis with the confidence band and the fitted model, one panel per triad.
Status write_svg_plot(const std::string& path, const AllanResult& r);

/// Short human summary (several lines) for stderr/stdout.
std::string summary_text(const AllanResult& r);

}  // namespace imurt::allan
