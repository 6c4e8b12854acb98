// The daemon's calibration and its reloads (calib_reload.hpp).
#include "imurt/pipeline/calib_reload.hpp"

#include <utility>

#include "imurt/calib_file/calib_file.hpp"

namespace imurt::pipeline {

Status check_for_corrector(const corrector::ImuCalibration& cal, corrector::CorrectorKind kind,
                           const corrector::WireScales& scales) {
  if (kind != corrector::CorrectorKind::kFixed) return {};
  const Status fits = corrector::FixedCorrector::check(cal, scales);
  if (fits) return {};
  return fail("outside the fixed-point corrector's bounds: " + fits.error().message);
}

Expected<LoadedCalibration> load_calibration_for(const std::string& path, corrector::CorrectorKind kind,
                                                 const corrector::WireScales& scales) {
  const auto file = calib_file::load_calibration_file(path);
  if (!file) return fail(file.error());  // names the file already
  auto cal = calib_file::to_imu_calibration(*file);
  if (!cal) return fail(path + ": " + cal.error().message);
  if (const Status fits = check_for_corrector(*cal, kind, scales); !fits)
    return fail(path + ": " + fits.error().message);
  LoadedCalibration out;
  out.cal = *cal;
  out.path = path;
  out.method = file->method;
  out.date = file->date;
  out.loaded_at = calib_file::utc_now_iso8601();
  return out;
}

CalibrationReloader::CalibrationReloader(LoadedCalibration initial, corrector::CorrectorKind kind,
                                         const corrector::WireScales& scales)
    : current_(std::move(initial)), kind_(kind), scales_(scales) {}

ReloadResult CalibrationReloader::reload() {
  if (current_.path.empty()) {
    ReloadResult r;
    r.status = ReloadStatus::kNoFile;
    r.message = "no calibration file was given at start-up: nothing to reload; the identity calibration stays";
    return r;
  }
  return load(std::string(current_.path));  // a copy: current_ is replaced there
}

ReloadResult CalibrationReloader::reload_from(const std::string& path) {
  if (path == current_.path) return reload();
  if (!path.empty()) return load(path);
  const std::string old = current_.path;
  current_ = LoadedCalibration{};
  current_.loaded_at = calib_file::utc_now_iso8601();
  ++ok_;
  ReloadResult r;
  r.status = ReloadStatus::kReloaded;
  r.message = "calibration file " + old + " no longer configured: the identity calibration is in effect (reload " +
              std::to_string(ok_) + ")";
  return r;
}

ReloadResult CalibrationReloader::load(const std::string& path) {
  ReloadResult r;
  auto next = load_calibration_for(path, kind_, scales_);
  if (!next) {
    ++rejected_;
    r.status = ReloadStatus::kRejected;
    const std::string& err = next.error().message;
    // The loader's messages start with the file name; say it once.
    const bool named = err.rfind(path + ":", 0) == 0;
    const std::string kept = current_.path.empty()
                                 ? std::string("the identity calibration")
                                 : "the calibration loaded at " + current_.loaded_at + " from " + current_.path +
                                       " (method " + current_.method + ", date " + current_.date + ")";
    r.message = (named ? "reload rejected: " : "reload of " + path + " rejected: ") + err + "; keeping " + kept;
    return r;
  }
  current_ = std::move(*next);
  ++ok_;
  r.status = ReloadStatus::kReloaded;
  r.message = "calibration reloaded from " + path + " (method " + current_.method + ", date " + current_.date +
              "; reload " + std::to_string(ok_) + ")";
  return r;
}

}  // namespace imurt::pipeline
