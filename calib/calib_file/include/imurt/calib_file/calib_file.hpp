// The calibration file (YAML) and imu_tk's .calib text format. Format: docs/formats.md.
// Convention everywhere: a = T K (raw - b); T unit diagonal, K diagonal (output units per raw unit), b in raw units.
// Not real-time code: loading and saving allocate; call them from a control thread, never per sample.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/core/identity.hpp"
#include "imurt/core/types.hpp"
#include "imurt/corrector/model.hpp"

namespace imurt::calib_file {

/// Units a triad's raw input may be in. kCount: sensor counts of an unknown scale (e.g. imu_tk recordings): such a
/// triad cannot feed the driver's corrector (whose input is SI), only tools that read the same counts.
enum class RawUnit { kCount, kMetersPerSecond2, kG, kRadPerSecond, kDegPerSecond };
/// Output units: SI only (the corrector writes m/s^2 and rad/s).
enum class OutputUnit { kMetersPerSecond2, kRadPerSecond };

/// "count", "m/s^2", "g", "rad/s", "deg/s"; parse returns nullopt for anything else.
const char* to_string(RawUnit u) noexcept;
const char* to_string(OutputUnit u) noexcept;
std::optional<RawUnit> parse_raw_unit(const std::string& s) noexcept;
std::optional<OutputUnit> parse_output_unit(const std::string& s) noexcept;

/// Standard deviations of the estimated parameters (from the solver's covariance), same units as the parameters.
/// T_std holds zeros where T is fixed (diagonal, and the lower triangle of an upper-triangular accelerometer T).
struct TriadStd {
  Eigen::Matrix3d T = Eigen::Matrix3d::Zero();
  Eigen::Vector3d K = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
};

/// Residuals of the fit, in `unit` (e.g. m/s^2 for |g| residuals, or "1" for unit-vector residuals).
struct ResidualStats {
  std::string unit;
  std::uint64_t count = 0;  ///< number of scalar residuals
  double rms = 0;
  double max_abs = 0;
  double final_cost = 0;             ///< 0.5 sum r^2 as the solver reports it
  std::vector<double> per_pose_rms;  ///< one per static pose / face, in file order (may be empty)
};

/// One calibrated triad as stored in the file.
struct TriadCalibration {
  corrector::TriadModel model;  ///< a = T K (raw - b)
  RawUnit raw_unit = RawUnit::kMetersPerSecond2;
  OutputUnit output_unit = OutputUnit::kMetersPerSecond2;
  std::optional<TriadStd> std;  ///< absent when the method gives no covariance
  std::optional<ResidualStats> residuals;
  std::optional<double> condition_number;  ///< of the solver's Jacobian (observability), when known
};

/// Everything a calibration file holds. At least one triad must be present; a missing one means identity.
struct CalibrationFile {
  int version = 1;
  std::optional<TriadCalibration> acc;
  std::optional<TriadCalibration> gyr;
  std::string method;                                         ///< "multi-pose", "six-face", "imu_tk-import", ...
  std::vector<std::pair<std::string, std::string>> settings;  ///< method settings, free form, in order
  DeviceIdentity device;              ///< the device the calibration belongs to (filter_version not stored)
  std::string date;                   ///< ISO 8601 UTC, e.g. 2026-12-13T19:20:00Z
  std::vector<std::string> warnings;  ///< e.g. poor excitation, rejected poses
};

/// Physical plausibility (docs/formats.md, "Plausibility"; rule 5 of docs/reliability.md). An IG1-class sensor
/// reports at most +-16 g and +-2000 deg/s (its largest range settings, ig1-protocol.md): a bias beyond that is
/// one it could never have measured. A MEMS scale factor is within a few percent of nominal: K (in SI per SI) outside
/// 0.8..1.25 is a unit or range mistake (g for m/s^2: 9.81, deg for rad: 57.3, a range setting: 2, 4, 8). IMU axes
/// are orthogonal to a degree or two: a misalignment T whose condition number exceeds 3 (two unit axes 37 degrees apart
/// or closer; an off-diagonal above ~1.15) is a near-singular model, not a sensor. Gravity on the Earth's surface
/// is 9.76..9.84 m/s^2 (9.7639 on Huascaran, 9.8337 at the poles).
inline constexpr double kAccFullScaleMps2 = 16.0 * kStandardGravity;
inline constexpr double kGyrFullScaleRadS = 2000.0 * kDegToRad;
inline constexpr double kScaleMin = 0.8, kScaleMax = 1.25;
inline constexpr double kMaxMisalignmentCondition = 3.0;
inline constexpr double kSiteGravityMin = 9.76, kSiteGravityMax = 9.84;

/// Checks a local gravity magnitude (m/s^2) against 9.76..9.84; the error names what the value likely is instead
/// (1: g, 32.2: ft/s^2, 981: cm/s^2) and starts with the number ("1: not a site gravity ...").
Status check_site_gravity(double g);
/// What a gravity value outside the site range likely is (": that is 1 g; give m/s^2 (e.g. 9.81)"), or "".
std::string site_gravity_hint(double g);

/// Current UTC time as ISO 8601 ("2026-12-13T19:20:00Z"), for CalibrationFile::date.
std::string utc_now_iso8601();

/// Checks one triad: finite values, T unit diagonal, K nonzero, T K well conditioned (cond < 1e8), units consistent
/// with `is_gyro`, and the physics above: cond(T) <= 3; with SI raw units, K within 0.8..1.25 and |b| within the
/// sensor's full scale (counts: T only, their scale is unknown), the error naming the likely unit mistake. The error
/// names the key below `field` and what was expected ("accelerometer.K: scale K[1] is 0 (expected nonzero)").
Status validate_triad(const TriadCalibration& t, bool is_gyro, const std::string& field);

/// Writes the YAML file (full precision, round-trips exactly). Validates first; the error names the file.
Status save_calibration(const std::string& path, const CalibrationFile& file);

/// Loads and validates the YAML file; the error names the file, line and column, the key and what was expected
/// ("cal.yaml:11:6: accelerometer.K: expected a sequence of 3 numbers, got 2 elements"). Never throws.
Expected<CalibrationFile> load_calibration_file(const std::string& path);

/// Converts a file to the corrector's model, whose input is SI as decoded from the wire (m/s^2, rad/s): raw units
/// g and deg/s are converted (b scaled, K divided); kCount is rejected (unknown count scale). Identity for a missing
/// triad. The error names the key ("accelerometer.raw_unit: ..."). Never throws.
Expected<corrector::ImuCalibration> to_imu_calibration(const CalibrationFile& file);

/// Loads and validates a calibration YAML file for the driver's corrector (load_calibration_file + to_imu_calibration).
/// The error names the file and the key and what was expected (wrong sizes, singular T K, NaN, unknown units...).
/// Never throws.
Expected<corrector::ImuCalibration> load_calibration(const std::string& path);

// ---- imu_tk .calib text: 3x3 misalignment T, blank line, 3x3 scale matrix (diagonal K), blank line, 3x1 bias b,
// whitespace separated, row major; a = T K (raw - b) in imu_tk's units (raw counts in, whatever the scale maps to).

/// Writes one triad in imu_tk's layout (17 significant digits, so imu_tk reads back the same doubles).
Status save_imu_tk_calib(const std::string& path, const corrector::TriadModel& model);
/// Reads one imu_tk .calib file: exactly 21 numbers; scale matrix must be diagonal, T diagonal 1, all finite. The error
/// names the file (and the line of a bad number).
Expected<corrector::TriadModel> load_imu_tk_calib(const std::string& path);

}  // namespace imurt::calib_file
