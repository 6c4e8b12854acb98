// The streaming daemon's calibration (docs/driver.md, "Calibration reload (SIGHUP)"): the last good calibration,
// which file it came from and when it was loaded, and re-reads of that file that replace it only when the new
// content is valid for the corrector in use (calib_file::load_calibration rules, plus FixedCorrector::check for the
// fixed-point corrector). A rejected reload changes nothing: the daemon keeps correcting with the last good one.
// Control-thread code (reads files, allocates); the caller publishes an accepted calibration to the RT loop
// (Pipeline::publish_calibration).
#pragma once

#include <cstdint>
#include <string>

#include "imurt/core/expected.hpp"
#include "imurt/corrector/corrector_stage.hpp"
#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/corrector/model.hpp"

namespace imurt::pipeline {

/// A calibration accepted for a corrector, and where it came from.
struct LoadedCalibration {
  corrector::ImuCalibration cal{};  ///< in the corrector's SI input units (m/s^2, rad/s as decoded)
  std::string path;                 ///< the file; empty for the identity default (no file)
  std::string method, date;         ///< the file's `method` and `date` (calibration time), empty without a file
  std::string loaded_at;            ///< ISO 8601 UTC time this process loaded it
};

/// Checks cal for a corrector: always fine for kFloat; for kFixed, FixedCorrector::check with scales (the error
/// names triad and element).
[[nodiscard]] Status check_for_corrector(const corrector::ImuCalibration& cal, corrector::CorrectorKind kind,
                                         const corrector::WireScales& scales);

/// Loads path (calib_file::load_calibration_file + to_imu_calibration) and checks it for the corrector. The error
/// names the file and the field (line, what was expected). Never throws.
[[nodiscard]] Expected<LoadedCalibration> load_calibration_for(const std::string& path, corrector::CorrectorKind kind,
                                                               const corrector::WireScales& scales);

enum class ReloadStatus {
  kReloaded,  ///< the file was valid: current() is the new calibration, publish it
  kRejected,  ///< missing / malformed / inconsistent / outside the corrector's bounds: current() unchanged
  kNoFile,    ///< started without a calibration file: nothing to re-read, identity stays
};

struct ReloadResult {
  ReloadStatus status = ReloadStatus::kNoFile;
  std::string message;  ///< one line, no prefix, no newline: what happened and what is in effect now
};

/// The last good calibration of a running daemon and its reload counters. One control thread.
class CalibrationReloader {
 public:
  /// initial: what the daemon started with (path empty: identity, nothing to reload). kind and scales: the
  /// corrector every reloaded file must fit.
  CalibrationReloader(LoadedCalibration initial, corrector::CorrectorKind kind, const corrector::WireScales& scales);

  /// Re-reads current().path (the file named at start-up; editors may have replaced it). kReloaded: current() is the
  /// new calibration; kRejected: current() is unchanged and the message gives the validator's reason and which
  /// calibration stays (loaded when, from where).
  ReloadResult reload();
  /// SIGHUP with a configuration that names another file: loads path instead (kRejected: current() and its path
  /// unchanged, so the next reload retries the old file); an empty path goes back to the identity calibration.
  /// The same path as current()'s is reload().
  ReloadResult reload_from(const std::string& path);

  [[nodiscard]] const LoadedCalibration& current() const noexcept { return current_; }
  [[nodiscard]] std::uint64_t reloads_ok() const noexcept { return ok_; }
  [[nodiscard]] std::uint64_t reloads_rejected() const noexcept { return rejected_; }

 private:
  ReloadResult load(const std::string& path);  // path replaces current_ when it is valid

  LoadedCalibration current_;  // its path is the file every reload re-reads
  corrector::CorrectorKind kind_;
  corrector::WireScales scales_;
  std::uint64_t ok_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace imurt::pipeline
