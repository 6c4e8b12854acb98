// to_calibration_file: the CalibrationFile every calibration front end writes, from hand-made method results (every
// field distinct, so a swapped or dropped field shows), and that the file saves and loads back.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "imurt/methods/to_calibration_file.hpp"

namespace c = imurt::calib_file;
namespace m = imurt::methods;
using Settings = std::vector<std::pair<std::string, std::string>>;

namespace {

imurt::corrector::TriadModel model(double base) {
  imurt::corrector::TriadModel t;
  // Distinct per base and field, and what a sensor can have (save_calibration checks that: rule 5).
  t.T(0, 1) = base * 1e-5;
  t.T(1, 2) = -base * 2e-5;
  t.K = Eigen::Vector3d::Ones() + Eigen::Vector3d(base, 1.1 * base, 1.2 * base) * 1e-4;
  t.b = Eigen::Vector3d(base + 1, base + 2, base + 3) * 1e-4;
  return t;
}

c::TriadStd std_dev(double base) {
  c::TriadStd s;
  s.T(0, 1) = base * 1e-6;
  s.K = Eigen::Vector3d(base, 2 * base, 3 * base) * 1e-7;
  s.b = Eigen::Vector3d(base, 2 * base, 3 * base) * 1e-4;
  return s;
}

c::ResidualStats residuals(double base, const char* unit) {
  c::ResidualStats r;
  r.unit = unit;
  r.count = static_cast<std::uint64_t>(base * 10);
  r.rms = base * 1e-3;
  r.max_abs = base * 3e-3;
  r.final_cost = base * 1e-5;
  r.per_pose_rms = {base * 1e-3, base * 2e-3};
  return r;
}

m::TriadFit fit(double base, const char* unit, double cond) {
  m::TriadFit f;
  f.solved = true;
  f.model = model(base);
  f.std = std_dev(base);
  f.residuals = residuals(base, unit);
  f.condition_number = cond;
  return f;
}

m::LinearFitResult linear(double base, double cond, std::vector<std::string> warnings) {
  m::LinearFitResult r;
  r.model = model(base);
  r.std = std_dev(base);
  r.residuals = residuals(base, "raw");
  r.condition_number = cond;
  r.warnings = std::move(warnings);
  return r;
}

void expect_triad(const std::optional<c::TriadCalibration>& got, double base, const char* unit, c::RawUnit raw,
                  c::OutputUnit out) {
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->model.T, model(base).T);
  EXPECT_EQ(got->model.K, model(base).K);
  EXPECT_EQ(got->model.b, model(base).b);
  EXPECT_EQ(got->raw_unit, raw);
  EXPECT_EQ(got->output_unit, out);
  ASSERT_TRUE(got->std.has_value());
  EXPECT_EQ(got->std->T, std_dev(base).T);
  EXPECT_EQ(got->std->K, std_dev(base).K);
  EXPECT_EQ(got->std->b, std_dev(base).b);
  ASSERT_TRUE(got->residuals.has_value());
  EXPECT_EQ(got->residuals->unit, unit);
  EXPECT_EQ(got->residuals->count, residuals(base, unit).count);
  EXPECT_EQ(got->residuals->rms, residuals(base, unit).rms);
  EXPECT_EQ(got->residuals->max_abs, residuals(base, unit).max_abs);
  EXPECT_EQ(got->residuals->final_cost, residuals(base, unit).final_cost);
  EXPECT_EQ(got->residuals->per_pose_rms, residuals(base, unit).per_pose_rms);
}

m::MultiPoseResult multi_pose_result() {
  m::MultiPoseResult r;
  r.acc = fit(100, "m/s^2", 12.5);
  r.gyr = fit(200, "1", 0);  // 0: condition number not computed
  r.chosen_k = 4;
  r.intervals.resize(37);
  r.init_interval = {0, 4};
  r.warnings = {"pose 3 rejected"};
  return r;
}

}  // namespace

TEST(CalibrationFileFromResults, MultiPoseFieldsStdDevsMethodAndSettings) {
  const std::vector<double> t{10.0, 10.5, 11.0, 11.5, 12.25, 13.0};
  m::MultiPoseOptions o;
  o.gravity = 9.81744;
  o.window = 51;
  m::FileContext ctx;
  ctx.device = {"LPMS-IG1", "2.5.0", "SN42", ""};
  ctx.date = "2026-12-13T19:20:00Z";
  ctx.settings = {{"source", "cal.cap"}};
  const c::CalibrationFile f = m::to_calibration_file(multi_pose_result(), o, t, ctx);

  EXPECT_EQ(f.method, "multi-pose");
  EXPECT_EQ(f.date, "2026-12-13T19:20:00Z");
  EXPECT_EQ(f.device.model, "LPMS-IG1");
  EXPECT_EQ(f.device.serial, "SN42");
  EXPECT_EQ(f.device.firmware, "2.5.0");
  expect_triad(f.acc, 100, "m/s^2", c::RawUnit::kMetersPerSecond2, c::OutputUnit::kMetersPerSecond2);
  expect_triad(f.gyr, 200, "1", c::RawUnit::kRadPerSecond, c::OutputUnit::kRadPerSecond);
  ASSERT_TRUE(f.acc->condition_number.has_value());
  EXPECT_EQ(*f.acc->condition_number, 12.5);
  EXPECT_FALSE(f.gyr->condition_number.has_value());
  EXPECT_EQ(f.warnings, std::vector<std::string>{"pose 3 rejected"});
  const Settings want{
      {"gravity_mps2", "9.81744"}, {"reference_mode", "false"},      {"window_samples", "51"},
      {"threshold_k", "4"},        {"static_intervals", "37"},       {"init_static_s", "2.25"},
      {"acc_bias_knots", "auto"},  {"acc_bias_knot_spacing_s", "0"}, {"acc_bias_rw_mps2_per_sqrt_s", "0"},
      {"source", "cal.cap"}};
  EXPECT_EQ(f.settings, want);
}

TEST(CalibrationFileFromResults, MultiPoseReferenceModeAndCounts) {
  m::MultiPoseOptions o;
  o.reference_mode = true;
  m::FileContext ctx;
  ctx.acc_raw_counts = ctx.gyr_raw_counts = true;
  const c::CalibrationFile f = m::to_calibration_file(multi_pose_result(), o, {0.0, 0.01, 0.02, 0.03, 0.04}, ctx);
  EXPECT_EQ(f.method, "multi-pose (imu_tk reference mode)");
  EXPECT_FALSE(f.date.empty());  // now
  EXPECT_EQ(f.acc->raw_unit, c::RawUnit::kCount);
  EXPECT_EQ(f.gyr->raw_unit, c::RawUnit::kCount);
  EXPECT_EQ(f.gyr->output_unit, c::OutputUnit::kRadPerSecond);
  ASSERT_GE(f.settings.size(), 2u);
  EXPECT_EQ(f.settings[1], (std::pair<std::string, std::string>{"reference_mode", "true"}));
}

TEST(CalibrationFileFromResults, SixFaceAndRateTable) {
  const auto acc = linear(300, 4.0, {"face +x short"});
  const auto gyr = linear(400, 6.0, {"rest only once"});
  m::SixFaceOptions so;
  so.gravity = 9.8;
  so.window = 201;
  m::RateTableOptions go;
  go.rates = Eigen::Vector3d(1.5, 2.0, 0.25);
  go.window = 201;
  m::FileContext ctx;
  ctx.gyr_raw_counts = true;  // e.g. acc from a capture, gyro from an imu_tk file
  ctx.date = "2026-01-01T00:00:00Z";
  const c::CalibrationFile f = m::to_calibration_file(&acc, so, &gyr, go, ctx);
  EXPECT_EQ(f.method, "six-face");
  expect_triad(f.acc, 300, "raw", c::RawUnit::kMetersPerSecond2, c::OutputUnit::kMetersPerSecond2);
  expect_triad(f.gyr, 400, "raw", c::RawUnit::kCount, c::OutputUnit::kRadPerSecond);
  EXPECT_EQ(*f.acc->condition_number, 4.0);
  EXPECT_EQ(*f.gyr->condition_number, 6.0);
  EXPECT_EQ(f.warnings, (std::vector<std::string>{"accelerometer: face +x short", "gyroscope: rest only once"}));
  const Settings want{{"gravity_mps2", "9.8"}, {"window_samples", "201"}, {"table_rates_radps", "1.5 2 0.25"}};
  EXPECT_EQ(f.settings, want);
}

TEST(CalibrationFileFromResults, SixFaceAccOnlyLeavesGyroIdentity) {
  const auto acc = linear(300, std::numeric_limits<double>::infinity(), {});
  m::FileContext ctx;
  ctx.settings = {{"hold_s", "5"}};
  const c::CalibrationFile f = m::to_calibration_file(&acc, {}, nullptr, {}, ctx);
  ASSERT_TRUE(f.acc.has_value());
  EXPECT_FALSE(f.acc->condition_number.has_value());  // not finite: left out
  EXPECT_FALSE(f.gyr.has_value());
  const Settings want{{"gravity_mps2", "9.80665"}, {"window_samples", "101"}, {"hold_s", "5"}};
  EXPECT_EQ(f.settings, want);
}

TEST(CalibrationFileFromResults, SavesAndLoadsBack) {
  m::FileContext ctx;
  ctx.device = {"LPMS-IG1", "2.5.0", "SN42", ""};
  ctx.date = "2026-12-13T19:20:00Z";
  const c::CalibrationFile f = m::to_calibration_file(multi_pose_result(), {}, {0.0, 1.0, 2.0, 3.0, 4.0}, ctx);
  const std::string path = (std::filesystem::temp_directory_path() / "imurt_calibration_file_test.yaml").string();
  const imurt::Status saved = c::save_calibration(path, f);
  ASSERT_TRUE(saved) << saved.error().message;
  const auto back = c::load_calibration_file(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->method, f.method);
  EXPECT_EQ(back->settings, f.settings);
  EXPECT_EQ(back->warnings, f.warnings);
  EXPECT_EQ(back->device.serial, "SN42");
  expect_triad(back->acc, 100, "m/s^2", c::RawUnit::kMetersPerSecond2, c::OutputUnit::kMetersPerSecond2);
  expect_triad(back->gyr, 200, "1", c::RawUnit::kRadPerSecond, c::OutputUnit::kRadPerSecond);
}
