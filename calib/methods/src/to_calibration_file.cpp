// CalibrationFile from method results (calibration_file.hpp).
#include "imurt/methods/to_calibration_file.hpp"

#include <cmath>

#include "imurt/text/format.hpp"

namespace imurt::methods {
namespace {

void start(calib_file::CalibrationFile& f, const char* method, const FileContext& ctx) {
  f.method = method;
  f.device = ctx.device;
  f.date = ctx.date.empty() ? calib_file::utc_now_iso8601() : ctx.date;
}

void finish(calib_file::CalibrationFile& f, const FileContext& ctx) {
  f.settings.insert(f.settings.end(), ctx.settings.begin(), ctx.settings.end());
}

}  // namespace

std::string setting_number(double v) {
  return text::format("%.9g", v);
}

calib_file::TriadCalibration to_triad_calibration(const corrector::TriadModel& model,
                                                  const calib_file::TriadStd& std_dev,
                                                  const calib_file::ResidualStats& residuals, double condition_number,
                                                  bool gyro, bool raw_counts) {
  calib_file::TriadCalibration t;
  t.model = model;
  t.raw_unit = raw_counts ? calib_file::RawUnit::kCount
                          : (gyro ? calib_file::RawUnit::kRadPerSecond : calib_file::RawUnit::kMetersPerSecond2);
  t.output_unit = gyro ? calib_file::OutputUnit::kRadPerSecond : calib_file::OutputUnit::kMetersPerSecond2;
  t.std = std_dev;
  t.residuals = residuals;
  if (std::isfinite(condition_number) && condition_number > 0) t.condition_number = condition_number;
  return t;
}

calib_file::CalibrationFile to_calibration_file(const MultiPoseResult& r, const MultiPoseOptions& opt,
                                                const std::vector<double>& t_s, const FileContext& ctx) {
  calib_file::CalibrationFile f;
  start(f, opt.reference_mode ? "multi-pose (imu_tk reference mode)" : "multi-pose", ctx);
  f.acc =
      to_triad_calibration(r.acc.model, r.acc.std, r.acc.residuals, r.acc.condition_number, false, ctx.acc_raw_counts);
  f.gyr =
      to_triad_calibration(r.gyr.model, r.gyr.std, r.gyr.residuals, r.gyr.condition_number, true, ctx.gyr_raw_counts);
  f.settings = {{"gravity_mps2", setting_number(opt.gravity)},
                {"reference_mode", opt.reference_mode ? "true" : "false"},
                {"window_samples", std::to_string(opt.window)},
                {"threshold_k", std::to_string(r.chosen_k)},
                {"static_intervals", std::to_string(r.intervals.size())}};
  const Interval& init = r.init_interval;
  if (!t_s.empty() && init.end < t_s.size() && init.start <= init.end)
    f.settings.emplace_back("init_static_s", setting_number(t_s[init.end] - t_s.front()));
  if (!opt.reference_mode) {  // acc bias model as requested (auto, 0: constant, S) and as fitted (0: constant)
    f.settings.emplace_back("acc_bias_knots", opt.acc_bias_knot_s ? setting_number(*opt.acc_bias_knot_s) : "auto");
    f.settings.emplace_back("acc_bias_knot_spacing_s", setting_number(r.acc_bias.knot_spacing_s));
    f.settings.emplace_back("acc_bias_rw_mps2_per_sqrt_s", setting_number(opt.acc_bias_rw));
  }
  f.warnings = r.warnings;
  finish(f, ctx);
  return f;
}

calib_file::CalibrationFile to_calibration_file(const LinearFitResult* acc, const SixFaceOptions& acc_opt,
                                                const LinearFitResult* gyr, const RateTableOptions& gyr_opt,
                                                const FileContext& ctx) {
  calib_file::CalibrationFile f;
  start(f, "six-face", ctx);
  if (acc) {
    f.settings.emplace_back("gravity_mps2", setting_number(acc_opt.gravity));
    f.settings.emplace_back("window_samples", std::to_string(acc_opt.window));
    f.acc =
        to_triad_calibration(acc->model, acc->std, acc->residuals, acc->condition_number, false, ctx.acc_raw_counts);
    for (const auto& w : acc->warnings) f.warnings.push_back("accelerometer: " + w);
  }
  if (gyr) {
    if (!acc) f.settings.emplace_back("window_samples", std::to_string(gyr_opt.window));
    const Eigen::Vector3d& w = gyr_opt.rates;
    f.settings.emplace_back("table_rates_radps",
                            setting_number(w(0)) + " " + setting_number(w(1)) + " " + setting_number(w(2)));
    f.gyr = to_triad_calibration(gyr->model, gyr->std, gyr->residuals, gyr->condition_number, true, ctx.gyr_raw_counts);
    for (const auto& m : gyr->warnings) f.warnings.push_back("gyroscope: " + m);
  }
  finish(f, ctx);
  return f;
}

}  // namespace imurt::methods
