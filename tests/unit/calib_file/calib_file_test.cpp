// Calibration YAML: round trip, validation with messages naming the field; imu_tk .calib import/export.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/corrector/model.hpp"
#include "temp_files.hpp"

namespace fs = std::filesystem;
using namespace imurt;
using namespace imurt::corrector;
using namespace imurt::calib_file;

namespace {

std::string tmp_path(const std::string& name) {
  return test::temp_path("imurt_calib_file", name);
}

using test::write_text;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CalibrationFile sample_file() {
  CalibrationFile f;
  f.method = "multi-pose";
  f.settings = {{"g", "9.81744"}, {"init_static_s", "50"}, {"reference_mode", "false"}};
  f.device = {"LPMS-IG1", "2.5.1", "SN123", ""};
  f.date = "2026-12-13T19:20:00Z";
  f.warnings = {"pose 7 rejected as an outlier"};
  TriadCalibration a;
  a.raw_unit = RawUnit::kCount;
  a.output_unit = OutputUnit::kMetersPerSecond2;
  a.model.T << 1, -0.00123456789012345, 0.0021, 0, 1, -0.0007, 0, 0, 1;
  a.model.K << 1.0 / 415.1, 1.0 / 413.3, 1.0 / 415.9;
  a.model.b << 32768.123456789, 32700.5, 33001.25;
  TriadStd sd;
  sd.T(0, 1) = 1e-5;
  sd.T(0, 2) = 2e-5;
  sd.T(1, 2) = 3e-5;
  sd.K << 1e-8, 2e-8, 3e-8;
  sd.b << 0.5, 0.6, 0.7;
  a.std = sd;
  ResidualStats rs;
  rs.unit = "m/s^2";
  rs.count = 3800;
  rs.rms = 0.0123;
  rs.max_abs = 0.05;
  rs.final_cost = 0.287;
  rs.per_pose_rms = {0.01, 0.012, 0.0099};
  a.residuals = rs;
  a.condition_number = 12.5;
  f.acc = a;
  TriadCalibration g;
  g.raw_unit = RawUnit::kRadPerSecond;
  g.output_unit = OutputUnit::kRadPerSecond;
  g.model.T << 1, 0.001, -0.002, 0.003, 1, 0.0004, -0.0005, 0.0006, 1;
  g.model.K << 1.001, 0.999, 1.0002;
  g.model.b << 0.01, -0.02, 0.003;
  f.gyr = g;
  return f;
}

// A valid file as text, for the malformed-input tests to mutate.
const char* kValidYaml = R"YAML(imurt_calibration: 1
convention: "a = T K (raw - b)"
date: 2026-12-13T19:20:00Z
device: {model: IG1, serial: "1", firmware: "2"}
method: six-face
settings: {g: "9.81"}
accelerometer:
  raw_unit: m/s^2
  output_unit: m/s^2
  T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]
  K: [1.01, 0.99, 1]
  b: [0.1, -0.1, 0.05]
gyroscope:
  raw_unit: deg/s
  output_unit: rad/s
  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  K: [0.0174532925199433, 0.0174532925199433, 0.0174532925199433]
  b: [0.5, 0.25, -1]
)YAML";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// Loads text and expects failure with every `needles` in the message, which starts with the file name.
void expect_rejected(const std::string& text, std::initializer_list<std::string> needles) {
  const std::string p = tmp_path("bad.yaml");
  write_text(p, text);
  const auto f = load_calibration_file(p);
  ASSERT_FALSE(f.has_value());
  const std::string& err = f.error().message;
  EXPECT_EQ(err.rfind(p + ":", 0), 0u) << "error must start with the file: " << err;
  for (const auto& n : needles) EXPECT_NE(err.find(n), std::string::npos) << "missing '" << n << "' in: " << err;
  const auto cal = load_calibration(p);
  ASSERT_FALSE(cal.has_value());
  EXPECT_EQ(cal.error().message, err);
}

}  // namespace

TEST(CalibFile, RoundTripIsExact) {
  const CalibrationFile f = sample_file();
  const std::string p = tmp_path("rt.yaml");
  const Status saved = save_calibration(p, f);
  ASSERT_TRUE(saved) << saved.error().message;
  const std::string text = read_text(p);
  EXPECT_NE(text.find("a = T K (raw - b)"), std::string::npos);
  EXPECT_NE(text.find("raw_unit: count"), std::string::npos);
  // PyYAML reads "1e-05" as a string: exponent forms carry a mantissa dot.
  EXPECT_NE(text.find("[0, 1.0e-05, 2.0e-05]"), std::string::npos) << text;
  const auto g = load_calibration_file(p);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  EXPECT_EQ(g->method, f.method);
  EXPECT_EQ(g->settings, f.settings);
  EXPECT_EQ(g->device.model, f.device.model);
  EXPECT_EQ(g->device.serial, f.device.serial);
  EXPECT_EQ(g->device.firmware, f.device.firmware);
  EXPECT_EQ(g->date, f.date);
  EXPECT_EQ(g->warnings, f.warnings);
  ASSERT_TRUE(g->acc && g->gyr);
  // Bit-exact doubles.
  EXPECT_EQ(g->acc->model.T, f.acc->model.T);
  EXPECT_EQ(g->acc->model.K, f.acc->model.K);
  EXPECT_EQ(g->acc->model.b, f.acc->model.b);
  EXPECT_EQ(g->gyr->model.T, f.gyr->model.T);
  EXPECT_EQ(g->gyr->model.K, f.gyr->model.K);
  EXPECT_EQ(g->gyr->model.b, f.gyr->model.b);
  EXPECT_EQ(g->acc->raw_unit, RawUnit::kCount);
  EXPECT_EQ(g->gyr->raw_unit, RawUnit::kRadPerSecond);
  ASSERT_TRUE(g->acc->std.has_value());
  EXPECT_EQ(g->acc->std->T, f.acc->std->T);
  EXPECT_EQ(g->acc->std->K, f.acc->std->K);
  EXPECT_EQ(g->acc->std->b, f.acc->std->b);
  ASSERT_TRUE(g->acc->residuals.has_value());
  EXPECT_EQ(g->acc->residuals->unit, "m/s^2");
  EXPECT_EQ(g->acc->residuals->count, 3800u);
  EXPECT_EQ(g->acc->residuals->rms, 0.0123);
  EXPECT_EQ(g->acc->residuals->max_abs, 0.05);
  EXPECT_EQ(g->acc->residuals->final_cost, 0.287);
  EXPECT_EQ(g->acc->residuals->per_pose_rms, f.acc->residuals->per_pose_rms);
  ASSERT_TRUE(g->acc->condition_number.has_value());
  EXPECT_EQ(*g->acc->condition_number, 12.5);
  EXPECT_FALSE(g->gyr->std.has_value());
  EXPECT_FALSE(g->gyr->residuals.has_value());
}

TEST(CalibFile, CountUnitsCannotFeedTheCorrector) {
  const std::string p = tmp_path("counts.yaml");
  ASSERT_TRUE(save_calibration(p, sample_file()));
  const auto cal = load_calibration(p);
  ASSERT_FALSE(cal.has_value());
  EXPECT_EQ(cal.error().message.rfind(p + ": accelerometer.raw_unit: 'count'", 0), 0u) << cal.error().message;
}

TEST(CalibFile, LoadConvertsGAndDegToSi) {
  const std::string p = tmp_path("valid.yaml");
  write_text(p, kValidYaml);
  const auto cal = load_calibration(p);
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  // Accelerometer already in m/s^2: unchanged.
  EXPECT_DOUBLE_EQ(cal->acc.K(0), 1.01);
  EXPECT_DOUBLE_EQ(cal->acc.b(1), -0.1);
  // Gyroscope in deg/s with K = deg->rad: in SI input K becomes 1 and b is in rad/s.
  EXPECT_NEAR(cal->gyr.K(0), 1.0, 1e-12);
  EXPECT_NEAR(cal->gyr.b(0), 0.5 * kDegToRad, 1e-15);
  // Same output for the same physical input.
  const Eigen::Vector3d raw_deg(10, -20, 30);
  const Eigen::Vector3d expect = Eigen::Vector3d(10 - 0.5, -20 - 0.25, 30 + 1) * 0.0174532925199433;
  EXPECT_LT((cal->gyr.apply(raw_deg * kDegToRad) - expect).norm(), 1e-12);
}

TEST(CalibFile, MissingTriadMeansIdentity) {
  std::string text = kValidYaml;
  text = text.substr(0, text.find("gyroscope:"));
  const std::string p = tmp_path("acc_only.yaml");
  write_text(p, text);
  const auto f = load_calibration_file(p);
  ASSERT_TRUE(f.has_value()) << f.error().message;
  EXPECT_FALSE(f->gyr.has_value());
  const auto cal = load_calibration(p);
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  EXPECT_EQ(cal->gyr.T, Eigen::Matrix3d::Identity());
  EXPECT_EQ(cal->gyr.K, Eigen::Vector3d::Ones());
  EXPECT_EQ(cal->gyr.b, Eigen::Vector3d::Zero());
}

TEST(CalibFile, RejectsWrongSizes) {
  expect_rejected(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [1.01, 0.99]"),
                  {":11:6: accelerometer.K: expected a sequence of 3 numbers, got 2 elements"});
  expect_rejected(replace(kValidYaml, "T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]", "T: [[1, 0.001, 0], [0, 1, 0]]"),
                  {":10:6: accelerometer.T: expected 3 rows of 3 numbers (row-major), got 2 rows"});
  expect_rejected(
      replace(kValidYaml, "T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]", "T: [[1, 0.001, 0], [0, 1], [0, 0, 1]]"),
      {":10:22: accelerometer.T[1]: expected a sequence of 3 numbers, got 2 elements"});
  expect_rejected(replace(kValidYaml, "b: [0.1, -0.1, 0.05]", "b: 0.1"),
                  {":12:6: accelerometer.b: expected a sequence of 3 numbers"});
}

TEST(CalibFile, RejectsNanInfAndNonNumbers) {
  expect_rejected(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [1.01, .nan, 1]"),
                  {":11:13: accelerometer.K[1]: expected a finite number, got '.nan'"});
  expect_rejected(replace(kValidYaml, "b: [0.5, 0.25, -1]", "b: [0.5, .inf, -1]"),
                  {":18:12: gyroscope.b[1]: expected a finite number, got '.inf'"});
  expect_rejected(replace(kValidYaml, "b: [0.5, 0.25, -1]", "b: [0.5, abc, -1]"),
                  {":18:12: gyroscope.b[1]: expected a number, got 'abc'"});
}

TEST(CalibFile, RejectsUnknownUnits) {
  expect_rejected(replace(kValidYaml, "raw_unit: m/s^2", "raw_unit: furlong"),
                  {":8:13: accelerometer.raw_unit: unknown unit 'furlong' (expected count, m/s^2, g, rad/s or deg/s)"});
  expect_rejected(replace(kValidYaml, "raw_unit: deg/s", "raw_unit: m/s^2"),
                  {":14:3: gyroscope.raw_unit: 'm/s^2' is not a gyroscope unit"});
  expect_rejected(replace(kValidYaml, "output_unit: rad/s", "output_unit: deg/s"),
                  {":15:16: gyroscope.output_unit: unknown unit 'deg/s' (expected m/s^2 or rad/s)"});
}

TEST(CalibFile, RejectsSingularAndBadDiagonal) {
  expect_rejected(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [1.01, 0, 1]"),
                  {":8:3: accelerometer.K: scale K[1] is 0 (expected nonzero)"});
  // Rows 0 and 1 equal: singular.
  expect_rejected(
      replace(kValidYaml, "T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]", "T: [[1, 1, 0], [1, 1, 0], [0, 0, 1]]"),
      {":8:3: accelerometer.T: near-singular misalignment (condition number inf"});
  expect_rejected(
      replace(kValidYaml, "T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]", "T: [[1.02, 0.001, 0], [0, 1, 0], [0, 0, 1]]"),
      {":8:3: accelerometer.T: diagonal must be 1"});
  // Counts have no known scale (no plausibility range for K): T K's conditioning still catches a vanishing K.
  expect_rejected(replace(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [1.01, 0.99, 1e-12]"), "raw_unit: m/s^2",
                          "raw_unit: count"),
                  {"accelerometer.T", "condition number"});
}

// Rule 5 (docs/reliability.md): finite values that no sensor has are refused, naming the likely unit mistake.
TEST(CalibFile, RejectsPhysicallyImplausibleValuesNamingTheLikelyMistake) {
  // Gyro raw in deg/s but K written as if rad/s (1 instead of 0.01745): 57.3 times too large.
  expect_rejected(
      replace(kValidYaml, "K: [0.0174532925199433, 0.0174532925199433, 0.0174532925199433]", "K: [1, 1, 1]"),
      {"gyroscope.K: scale K[0]", "expected 0.8..1.25", "57.3 times", "probably in rad/s"});
  // Acc raw labelled m/s^2 with K 9.81: the data was in g.
  expect_rejected(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [9.80665, 9.80665, 9.80665]"),
                  {"accelerometer.K: scale K[0]", "9.81 times", "probably in g"});
  // A range setting mixed up: a factor of 2.
  expect_rejected(replace(kValidYaml, "K: [1.01, 0.99, 1]", "K: [2.01, 1.99, 2]"),
                  {"accelerometer.K", "a factor of 2", "range setting"});
  // A bias beyond +-16 g: a value the sensor could never have measured.
  expect_rejected(replace(kValidYaml, "b: [0.1, -0.1, 0.05]", "b: [0.1, -0.1, 200]"),
                  {"accelerometer.b: bias b[2] = 200", "beyond the sensor's full scale", "16 g"});
  // A gyro bias of 3000 deg/s.
  expect_rejected(replace(kValidYaml, "b: [0.5, 0.25, -1]", "b: [0.5, 3000, -1]"),
                  {"gyroscope.b: bias b[1] = 3000", "2000 deg/s"});
  // A misalignment of 1.5 (condition number 4; a real IMU's off-diagonals are ~0.01) is not a sensor's.
  expect_rejected(
      replace(kValidYaml, "T: [[1, 0.001, 0], [0, 1, 0], [0, 0, 1]]", "T: [[1, 1.5, 0], [0, 1, 0], [0, 0, 1]]"),
      {"accelerometer.T: near-singular misalignment", "expected <= 3"});
  // The valid file itself loads (the limits leave a real sensor alone).
  const std::string p = tmp_path("ok.yaml");
  write_text(p, kValidYaml);
  EXPECT_TRUE(load_calibration_file(p).has_value());
}

TEST(CalibFile, SiteGravityIsCheckedWithTheLikelyUnit) {
  for (const double g : {9.80665, 9.7639, 9.8337, 9.81}) EXPECT_TRUE(check_site_gravity(g)) << g;
  const auto msg = [](double g) {
    const Status s = check_site_gravity(g);
    EXPECT_FALSE(s) << g;
    return s ? std::string() : s.error().message;
  };
  EXPECT_NE(msg(1.0).find("that is 1 g"), std::string::npos) << msg(1.0);
  EXPECT_NE(msg(32.174).find("ft/s^2"), std::string::npos) << msg(32.174);
  EXPECT_NE(msg(980.665).find("cm/s^2"), std::string::npos) << msg(980.665);
  EXPECT_NE(msg(9.9).find("no place on the Earth's surface"), std::string::npos) << msg(9.9);
  EXPECT_NE(msg(9.9).find("expected 9.76..9.84 m/s^2"), std::string::npos) << msg(9.9);
  EXPECT_FALSE(check_site_gravity(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(check_site_gravity(0));
}

TEST(CalibFile, RejectsMissingAndUnknownFields) {
  expect_rejected(replace(kValidYaml, "  b: [0.1, -0.1, 0.05]\n", ""),
                  {":8:3: accelerometer.b: missing, expected a sequence of 3 numbers"});
  expect_rejected(replace(kValidYaml, "method: six-face\n", ""), {":1:1: method: missing"});
  expect_rejected(replace(kValidYaml, "convention: \"a = T K (raw - b)\"\n", ""), {":1:1: convention: missing"});
  expect_rejected(replace(kValidYaml, "convention: \"a = T K (raw - b)\"", "convention: \"raw = M a + b\""),
                  {":2:13: convention: expected \"a = T K (raw - b)\", got \"raw = M a + b\""});
  expect_rejected(replace(kValidYaml, "imurt_calibration: 1", "imurt_calibration: 2"),
                  {":1:20: imurt_calibration: unsupported version"});
  expect_rejected(replace(kValidYaml, "  b: [0.1, -0.1, 0.05]", "  bias: [0.1, -0.1, 0.05]"),
                  {":12:3: accelerometer.bias: unknown key (expected one of: raw_unit, output_unit, T, K, b, "});
  std::string no_triads = kValidYaml;
  no_triads = no_triads.substr(0, no_triads.find("accelerometer:"));
  expect_rejected(no_triads,
                  {":1:1: accelerometer: missing, expected at least one of 'accelerometer' and 'gyroscope'"});
}

TEST(CalibFile, RejectsBrokenYamlAndMissingFile) {
  expect_rejected("imurt_calibration: [1\n", {":2:1: not valid YAML"});
  expect_rejected("- just\n- a list\n", {":1:1: expected a YAML map at the top level"});
  const std::string missing = tmp_path("does_not_exist.yaml");
  const auto f = load_calibration_file(missing);
  ASSERT_FALSE(f.has_value());
  EXPECT_EQ(f.error().message, missing + ": cannot open for reading: No such file or directory");
  EXPECT_EQ(f.error().code, ENOENT);
}

TEST(CalibFile, SaveRefusesInvalidCalibration) {
  CalibrationFile f = sample_file();
  f.acc->model.K(2) = std::numeric_limits<double>::quiet_NaN();
  const std::string p = tmp_path("refused.yaml");
  std::remove(p.c_str());
  const Status nan = save_calibration(p, f);
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().message, p + ": not saved: accelerometer: expected finite numbers, found NaN or inf");
  EXPECT_FALSE(fs::exists(p));
  CalibrationFile empty;
  const Status nothing = save_calibration(p, empty);
  ASSERT_FALSE(nothing);
  EXPECT_NE(nothing.error().message.find("nothing to save"), std::string::npos) << nothing.error().message;
}

TEST(CalibFile, ValidateTriadChecksUnitsPerTriad) {
  TriadCalibration t;
  t.raw_unit = RawUnit::kG;
  t.output_unit = OutputUnit::kMetersPerSecond2;
  t.model.K.setConstant(9.80665);  // m/s^2 per g
  const Status acc = validate_triad(t, false, "accelerometer");
  EXPECT_TRUE(acc) << acc.error().message;
  const Status gyr = validate_triad(t, true, "gyroscope");
  ASSERT_FALSE(gyr);
  EXPECT_EQ(gyr.error().message.rfind("gyroscope.raw_unit: 'g' is not a gyroscope unit", 0), 0u) << gyr.error().message;
}

TEST(ImuTkCalib, RoundTripAndLayout) {
  TriadModel m;
  m.T << 1, -0.0012, 0.0034, 0, 1, -0.0056, 0, 0, 1;
  m.K << 0.0024096385542168677, 0.0024213075060532689, 0.0024096385542168677;
  m.b << 32768.5, 33012.25, 32950.125;
  const std::string p = tmp_path("x_acc.calib");
  const Status saved = save_imu_tk_calib(p, m);
  ASSERT_TRUE(saved) << saved.error().message;
  // imu_tk's layout: 3 rows of T, blank, 3 rows of the diagonal scale matrix, blank, 3 bias lines, blank.
  const std::string text = read_text(p);
  std::istringstream ls(text);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(ls, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 12u) << text;
  EXPECT_TRUE(lines[3].empty());
  EXPECT_TRUE(lines[7].empty());
  EXPECT_TRUE(lines[11].empty());
  EXPECT_EQ(lines[8], "32768.5");
  EXPECT_EQ(lines[4].substr(lines[4].find(' ')), " 0 0");
  const auto back = load_imu_tk_calib(p);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->T, m.T);
  EXPECT_EQ(back->K, m.K);
  EXPECT_EQ(back->b, m.b);
}

TEST(ImuTkCalib, ReadsImuTkOwnOutput) {
  // As imu_tk's Eigen stream output writes it (6 significant digits, aligned with spaces).
  const std::string p = tmp_path("imu_tk_gyro.calib");
  write_text(p,
             "          1  0.00927517  -0.0209903\n"
             "  0.0031558           1  -0.0150434\n"
             " -0.0214516  0.00364289           1\n\n"
             "0.000209663           0           0\n"
             "          0 0.000209732           0\n"
             "          0           0 0.000209927\n\n"
             "32765.2\n32765.8\n32767.3\n\n");
  const auto m = load_imu_tk_calib(p);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_DOUBLE_EQ(m->T(0, 1), 0.00927517);
  EXPECT_DOUBLE_EQ(m->T(2, 0), -0.0214516);
  EXPECT_DOUBLE_EQ(m->K(1), 0.000209732);
  EXPECT_DOUBLE_EQ(m->b(2), 32767.3);
}

TEST(ImuTkCalib, RejectsMalformed) {
  const std::string p = tmp_path("bad.calib");
  // The message when text is rejected (an empty string when it is accepted).
  auto rejected = [&](const std::string& text) {
    write_text(p, text);
    const auto m = load_imu_tk_calib(p);
    return m ? std::string() : m.error().message;
  };
  std::string err = rejected("1 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n1\n2\n");
  EXPECT_NE(err.find(p + ": expected 21 numbers"), std::string::npos) << err;
  EXPECT_NE(err.find("found 20"), std::string::npos) << err;
  EXPECT_NE(err.find("bias"), std::string::npos) << err;
  err = rejected("1 0 0\n0 1 0\n0 0 1\n\n1 0.5 0\n0 1 0\n0 0 1\n\n1\n2\n3\n");
  EXPECT_NE(err.find("diagonal scale matrix"), std::string::npos) << err;
  err = rejected("1 0 0\n0 1 x\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n1\n2\n3\n");
  EXPECT_NE(err.find(p + ":2: expected a finite number in the misalignment matrix T, got 'x'"), std::string::npos)
      << err;
  err = rejected("1 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n1\n2\n3\n4\n");
  EXPECT_NE(err.find(p + ":12: unexpected extra value '4'"), std::string::npos) << err;
  err = rejected("2 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n1\n2\n3\n");
  EXPECT_NE(err.find("diagonal must be 1"), std::string::npos) << err;
  err = rejected("1 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 nan 0\n0 0 1\n\n1\n2\n3\n");
  EXPECT_NE(err.find("finite"), std::string::npos) << err;
  const auto none = load_imu_tk_calib(tmp_path("none.calib"));
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.error().message.find("none.calib: cannot open for reading"), std::string::npos)
      << none.error().message;
}
