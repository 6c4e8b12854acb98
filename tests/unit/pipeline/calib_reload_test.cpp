// The daemon's calibration reloads: a valid file replaces the calibration, anything invalid (missing, malformed,
// NaN, singular, outside the fixed-point bounds) is rejected with the validator's message and the last good
// calibration stays, bit for bit. The SIGHUP flag: tests/unit/cli/signals_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "imurt/pipeline/calib_reload.hpp"
#include "temp_files.hpp"

using namespace imurt;
using namespace imurt::pipeline;

namespace {

std::string tmp_path(const std::string& name) {
  return ::testing::TempDir() + "imurt_calib_reload_" + std::to_string(::getpid()) + "_" + name;
}

using imurt::test::write_text;

// A calibration file with accelerometer K and b as given (T = identity) and a fixed gyroscope.
std::string calib_yaml(const std::string& acc_K, const std::string& acc_b, const std::string& acc_T = "",
                       const std::string& date = "2026-12-13T19:20:00Z") {
  return "imurt_calibration: 1\nconvention: \"a = T K (raw - b)\"\ndate: " + date +
         "\nmethod: six-face\naccelerometer:\n  raw_unit: m/s^2\n  output_unit: m/s^2\n  T: " +
         (acc_T.empty() ? "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]" : acc_T) + "\n  K: " + acc_K + "\n  b: " + acc_b +
         "\ngyroscope:\n  raw_unit: rad/s\n  output_unit: rad/s\n  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
         "  K: [1, 1, 1]\n  b: [0.001, -0.002, 0.003]\n";
}

const corrector::WireScales kScales{};  // 16-bit wire defaults: 1000 counts per g, 10 counts per deg/s

bool same(const corrector::ImuCalibration& a, const corrector::ImuCalibration& b) {
  return a.acc.T == b.acc.T && a.acc.K == b.acc.K && a.acc.b == b.acc.b && a.gyr.T == b.gyr.T && a.gyr.K == b.gyr.K &&
         a.gyr.b == b.gyr.b;
}

CalibrationReloader start_with(const std::string& path, corrector::CorrectorKind kind) {
  auto initial = load_calibration_for(path, kind, kScales);
  EXPECT_TRUE(initial.has_value()) << initial.error().message;
  return CalibrationReloader(initial ? *initial : LoadedCalibration{}, kind, kScales);
}

}  // namespace

TEST(CalibReload, AValidReplacementTakesEffect) {
  const std::string p = tmp_path("good.yaml");
  write_text(p, calib_yaml("[1.01, 0.99, 1]", "[0.1, -0.1, 0.05]"));
  CalibrationReloader r = start_with(p, corrector::CorrectorKind::kFloat);
  EXPECT_EQ(r.current().path, p);
  EXPECT_EQ(r.current().method, "six-face");
  EXPECT_EQ(r.current().date, "2026-12-13T19:20:00Z");
  EXPECT_FALSE(r.current().loaded_at.empty());
  EXPECT_DOUBLE_EQ(r.current().cal.acc.K(0), 1.01);

  write_text(p, calib_yaml("[1.1, 1.2, 0.9]", "[0.5, 0.4, -0.3]", "", "2027-01-02T03:04:05Z"));
  const ReloadResult res = r.reload();
  ASSERT_EQ(res.status, ReloadStatus::kReloaded) << res.message;
  EXPECT_NE(res.message.find("calibration reloaded from " + p), std::string::npos) << res.message;
  EXPECT_NE(res.message.find("method six-face, date 2027-01-02T03:04:05Z"), std::string::npos) << res.message;
  EXPECT_DOUBLE_EQ(r.current().cal.acc.K(1), 1.2);
  EXPECT_DOUBLE_EQ(r.current().cal.acc.b(2), -0.3);
  EXPECT_EQ(r.current().date, "2027-01-02T03:04:05Z");
  EXPECT_EQ(r.reloads_ok(), 1u);
  EXPECT_EQ(r.reloads_rejected(), 0u);
  std::filesystem::remove(p);
}

TEST(CalibReload, AnInvalidFileIsRejectedAndTheLastGoodCalibrationStays) {
  const std::string p = tmp_path("keep.yaml");
  write_text(p, calib_yaml("[1.01, 0.99, 1]", "[0.1, -0.1, 0.05]"));
  CalibrationReloader r = start_with(p, corrector::CorrectorKind::kFloat);
  const LoadedCalibration good = r.current();
  struct Case {
    std::string text;                  // file content; empty: the file is missing
    std::vector<std::string> needles;  // in the message
  };
  const std::vector<Case> cases = {
      {calib_yaml("[1.01, .nan, 1]", "[0.1, -0.1, 0.05]"), {"accelerometer.K[1]", "finite"}},
      {calib_yaml("[1.01, 0.99, 1]", "[0.1, -0.1, 0.05]", "[[1, 1, 0], [1, 1, 0], [0, 0, 1]]"),
       {"accelerometer.T", "singular"}},
      {calib_yaml("[1.01, 0.99]", "[0.1, -0.1, 0.05]"), {"accelerometer.K", "3 numbers"}},
      {"imurt_calibration: [1\n", {"not valid YAML"}},
      {"", {p}},
  };
  std::uint64_t rejected = 0;
  for (const Case& c : cases) {
    if (c.text.empty()) {
      std::filesystem::remove(p);
    } else {
      write_text(p, c.text);
    }
    const ReloadResult res = r.reload();
    EXPECT_EQ(res.status, ReloadStatus::kRejected) << res.message;
    EXPECT_EQ(r.reloads_rejected(), ++rejected);
    // The file is named once, by the loader's message ("F: field ..." or "F: cannot ...").
    EXPECT_EQ(res.message.rfind("reload rejected: " + p + ":", 0), 0u) << res.message;
    EXPECT_EQ(res.message.find(p + " rejected"), std::string::npos) << res.message;
    for (const auto& n : c.needles) EXPECT_NE(res.message.find(n), std::string::npos) << n << " in " << res.message;
    EXPECT_NE(res.message.find("; keeping the calibration loaded at " + good.loaded_at + " from " + p),
              std::string::npos)
        << res.message;
    EXPECT_TRUE(same(r.current().cal, good.cal));
    EXPECT_EQ(r.current().loaded_at, good.loaded_at);
  }
  EXPECT_EQ(r.reloads_ok(), 0u);
  // The file repaired: the next reload takes it.
  write_text(p, calib_yaml("[1.02, 0.98, 1]", "[0.2, -0.2, 0.1]"));
  EXPECT_EQ(r.reload().status, ReloadStatus::kReloaded);
  EXPECT_DOUBLE_EQ(r.current().cal.acc.K(0), 1.02);
  EXPECT_EQ(r.reloads_ok(), 1u);
  EXPECT_EQ(r.reloads_rejected(), rejected);
  std::filesystem::remove(p);
}

TEST(CalibReload, TheFixedPointCorrectorAlsoChecksItsBounds) {
  // A file a sensor can have (K within 0.8..1.25: docs/reliability.md, rule 5) on a wire whose acc count is 0.3 m/s^2:
  // T K q / LSB = 1.01 * 0.3 / 1e-5 = 30300 output LSB per count fits the fixed-point coefficient bound (32767),
  // K = 1.2 (36000) does not.
  corrector::WireScales coarse;
  coarse.acc_si_per_count = 0.3;
  const std::string p = tmp_path("fixed.yaml"), big = calib_yaml("[1.2, 1, 1]", "[0, 0, 0]");
  write_text(p, calib_yaml("[1.01, 0.99, 1]", "[0.1, -0.1, 0.05]"));
  const auto start = [&](corrector::CorrectorKind kind) {
    auto initial = load_calibration_for(p, kind, coarse);
    EXPECT_TRUE(initial.has_value()) << initial.error().message;
    return CalibrationReloader(initial ? *initial : LoadedCalibration{}, kind, coarse);
  };
  CalibrationReloader fixed = start(corrector::CorrectorKind::kFixed);
  CalibrationReloader flt = start(corrector::CorrectorKind::kFloat);
  write_text(p, big);
  const ReloadResult rf = fixed.reload();
  EXPECT_EQ(rf.status, ReloadStatus::kRejected);
  EXPECT_NE(rf.message.find("fixed-point"), std::string::npos) << rf.message;
  EXPECT_NE(rf.message.find("accelerometer"), std::string::npos) << rf.message;
  EXPECT_DOUBLE_EQ(fixed.current().cal.acc.K(0), 1.01);
  EXPECT_EQ(flt.reload().status, ReloadStatus::kReloaded);
  EXPECT_DOUBLE_EQ(flt.current().cal.acc.K(0), 1.2);
  // The same check at start-up.
  const auto refused = load_calibration_for(p, corrector::CorrectorKind::kFixed, coarse);
  ASSERT_FALSE(refused.has_value());
  const std::string& err = refused.error().message;
  EXPECT_NE(err.find(p + ": outside the fixed-point corrector's bounds"), std::string::npos) << err;
  std::filesystem::remove(p);
}

TEST(CalibReload, WithoutAFileThereIsNothingToReload) {
  CalibrationReloader r(LoadedCalibration{}, corrector::CorrectorKind::kFloat, kScales);
  const ReloadResult res = r.reload();
  EXPECT_EQ(res.status, ReloadStatus::kNoFile);
  EXPECT_NE(res.message.find("nothing to reload"), std::string::npos) << res.message;
  EXPECT_TRUE(same(r.current().cal, corrector::ImuCalibration{}));
  EXPECT_EQ(r.reloads_ok() + r.reloads_rejected(), 0u);
}

// SIGHUP with a configuration naming another file: it replaces the calibration when valid; a refused one keeps the
// old calibration and its path (the next plain reload re-reads the old file); no file goes back to the identity.
TEST(CalibReload, ReloadFromAnotherFileOrNone) {
  const std::string a = tmp_path("from_a.yaml"), b = tmp_path("from_b.yaml"), bad = tmp_path("from_bad.yaml");
  write_text(a, calib_yaml("[1.01, 0.99, 1]", "[0.1, -0.1, 0.05]"));
  write_text(b, calib_yaml("[1.1, 1.2, 0.9]", "[0.5, 0.4, -0.3]"));
  write_text(bad, calib_yaml("[1, .nan, 1]", "[0, 0, 0]"));
  CalibrationReloader r = start_with(a, corrector::CorrectorKind::kFloat);

  ReloadResult res = r.reload_from(bad);
  ASSERT_EQ(res.status, ReloadStatus::kRejected) << res.message;
  EXPECT_NE(res.message.find(bad), std::string::npos) << res.message;
  EXPECT_NE(res.message.find("keeping the calibration loaded at " + r.current().loaded_at + " from " + a),
            std::string::npos)
      << res.message;
  EXPECT_EQ(r.current().path, a);
  EXPECT_DOUBLE_EQ(r.current().cal.acc.K(0), 1.01);

  res = r.reload_from(b);
  ASSERT_EQ(res.status, ReloadStatus::kReloaded) << res.message;
  EXPECT_EQ(r.current().path, b);
  EXPECT_DOUBLE_EQ(r.current().cal.acc.K(1), 1.2);

  res = r.reload_from("");
  ASSERT_EQ(res.status, ReloadStatus::kReloaded) << res.message;
  EXPECT_NE(res.message.find(b + " no longer configured: the identity calibration"), std::string::npos) << res.message;
  EXPECT_TRUE(r.current().path.empty());
  EXPECT_TRUE(same(r.current().cal, corrector::ImuCalibration{}));
  EXPECT_EQ(r.reload_from("").status, ReloadStatus::kNoFile);
  EXPECT_EQ(r.reloads_ok(), 2u);
  EXPECT_EQ(r.reloads_rejected(), 1u);
  for (const auto& p : {a, b, bad}) std::filesystem::remove(p);
}
