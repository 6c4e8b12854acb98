// Rules 5-8 and "Progress and noise" of docs/reliability.md, through the imurt executable: implausible values name
// the likely unit mistake (5), a quantity the data does not carry is an error (6), a result that is not a measurement
// is not printed as one (7), repeated timestamps are accepted and only a step back is refused (8), progress on a
// terminal and no solver log unless asked. Inputs come from `imurt sim` and `imurt replay` (a few seconds in all).
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using imurt::test::CliRun;

CliRun run(const std::vector<std::string>& args) {
  return imurt::test::run_cli(args);
}

std::string read_text(const std::string& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

// Runs imurt with stderr (and stdout) on a pseudo-terminal, as a user's shell would: the output as the terminal saw it.
CliRun run_on_tty(const std::vector<std::string>& args) {
  CliRun r;
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return r;
  if (pid == 0) {
    std::vector<char*> argv;
    std::string exe = IMURT_CLI;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child has exited and closed the slave
    r.output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(master);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  return r;
}

struct CsvRow {
  long long t_ns;
  double gyr[3], acc[3];
};

std::vector<CsvRow> read_euroc(const std::string& path) {
  std::vector<CsvRow> rows;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    CsvRow r{};
    if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf,%lf,%lf", &r.t_ns, &r.gyr[0], &r.gyr[1], &r.gyr[2], &r.acc[0],
                    &r.acc[1], &r.acc[2]) == 7)
      rows.push_back(r);
  }
  return rows;
}

class CliRules : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("imurt_cli_rules_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // A simulated recording (capture), made once per name.
  std::string sim(const std::string& name, const std::vector<std::string>& flags) {
    const std::string p = path(name);
    if (fs::exists(p)) return p;
    std::vector<std::string> args{"sim", "--out", p, "--seed", "3"};
    args.insert(args.end(), flags.begin(), flags.end());
    const CliRun r = run(args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return p;
  }

  // The simulator's multi-pose recording as EuRoC rows (through imurt replay).
  std::vector<CsvRow> multi_pose_rows() {
    const std::string cap = sim("mp.cap", {"--profile", "multi-pose"});
    const std::string csv = path("mp.csv");
    const CliRun r = run({"replay", cap, "--csv", csv});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    auto rows = read_euroc(csv);
    EXPECT_GT(rows.size(), 20000u);
    return rows;
  }

  // imu_tk's two files ("t x y z"), the time printed by `time` and the gyro changed by `gyro` (t in s).
  void write_imu_tk(const std::vector<CsvRow>& rows, const std::string& acc, const std::string& gyr,
                    const std::function<std::string(double)>& time,
                    const std::function<void(double, double*)>& gyro = {}) {
    std::ofstream a(acc), g(gyr);
    char buf[160];
    for (const CsvRow& r : rows) {
      const double t = static_cast<double>(r.t_ns) * 1e-9;
      double w[3] = {r.gyr[0], r.gyr[1], r.gyr[2]};
      if (gyro) gyro(t, w);
      const std::string ts = time(t);
      std::snprintf(buf, sizeof buf, "%s %.9g %.9g %.9g\n", ts.c_str(), r.acc[0], r.acc[1], r.acc[2]);
      a << buf;
      std::snprintf(buf, sizeof buf, "%s %.9g %.9g %.9g\n", ts.c_str(), w[0], w[1], w[2]);
      g << buf;
    }
  }
  static std::string micro(double t) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6f", t);
    return b;
  }

 private:
  fs::path dir_;
};

// ---------------- rule 5: finite but absurd values ----------------

TEST_F(CliRules, Rule5GravityAndTableRatesThatNoSiteOrGyroHasNameTheLikelyUnit) {
  const std::string f = path("unused.csv");  // the flags are checked before any file is read
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> says;
    int exit_code = 1;  // 2: refused while parsing the flags (a usage error)
  };
  const std::vector<Case> cases{
      {{"calib", "multi-pose", "--acc", f, "--g", "1"},
       {"--g '1': expected a site gravity in m/s^2 in [9.76, 9.84]", "that is 1 g"},
       2},
      {{"calib", "six-face", "--acc", f, "--g", "981"}, {"--g '981'", "cm/s^2"}, 2},
      {{"calib", "six-face", "--acc", f, "--g", "9.9"}, {"--g '9.9'", "in [9.76, 9.84]"}, 2},
      {{"calib", "capture", "--port", "/dev/null", "--method", "six-face", "--g", "32.2"}, {"--g '32.2'", "ft/s^2"}, 2},
      {{"calib", "six-face", "--gyro", f, "--rates", "90"},
       {"--rates '90': expected a table rate magnitude in rad/s", "if 90 is deg/s, give --rates 1.5708"},
       2},
      {{"calib", "six-face", "--gyro", f, "--rates", "0"}, {"--rates '0': expected a table rate magnitude"}, 2},
  };
  for (const Case& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
    for (const auto& s : c.says) EXPECT_TRUE(has(r.output, s)) << "no '" << s << "' in: " << r.output;
  }
}

TEST_F(CliRules, Rule5ACalibrationFileNoSensorCouldHaveIsRefused) {
  const std::string cap = sim("short.cap", {"--duration", "0.2"});
  const std::string cal = path("bad.yaml");
  std::ofstream(cal) << R"YAML(imurt_calibration: 1
convention: "a = T K (raw - b)"
date: 2026-12-13T19:20:00Z
device: {model: IG1, serial: "1", firmware: "2"}
method: six-face
settings: {}
accelerometer:
  raw_unit: m/s^2
  output_unit: m/s^2
  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  K: [1, 1, 1]
  b: [0, 0, 0]
gyroscope:
  raw_unit: deg/s
  output_unit: rad/s
  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  K: [1, 1, 1]
  b: [0, 0, 0]
)YAML";
  const CliRun r = run({"replay", cap, "--calib", cal, "--csv", path("out.csv")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "gyroscope.K: scale K[0]")) << r.output;
  EXPECT_TRUE(has(r.output, "probably in rad/s")) << r.output;
}

// ---------------- rule 6: what the data does not carry ----------------

TEST_F(CliRules, Rule6AnOutputOrTriadTheDataDoesNotCarryIsAnErrorNotZeros) {
  const std::string acc_only = sim("acc_only.cap", {"--profile", "multi-pose", "--mask", "1"});
  CliRun r = run({"replay", acc_only, "--csv", path("x.csv")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "transmit mask 0x1 has no gyro I or II raw output")) << r.output;
  EXPECT_FALSE(fs::exists(path("x.csv")));
  r = run({"calib", "multi-pose", "--acc", acc_only});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, acc_only + ": holds no gyroscope samples")) << r.output;
  r = run({"calib", "six-face", "--gyro", acc_only, "--rates", "1"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "holds no gyroscope samples")) << r.output;
  // The gyro asked for is not in the mask (gyro I and temperature only: 0x10005).
  const std::string gyro_i = sim("gyro_i.cap", {"--duration", "0.2", "--mask", "10005"});
  r = run({"replay", gyro_i, "--gyro", "ii", "--csv", path("y.csv")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "has no gyro II raw output (bit 3; --gyro ii)")) << r.output;
  // The same for a live stream, before any device is opened.
  r = run({"stream", "--port", path("no_such_port"), "--mask", "10001"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "--mask 10001: transmit mask 0x10001 has no gyro I or II raw output")) << r.output;
  // Kalibr's file needs both triads.
  const std::string acc_static = sim("acc_static.cap", {"--duration", "20", "--mask", "1"});
  r = run({"allan", acc_static, "--kalibr", path("k.yaml")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "Kalibr needs both gyroscope and accelerometer")) << r.output;
}

// ---------------- rule 7: not a measurement, not printed as one ----------------

TEST_F(CliRules, Rule7AnAllanTermNotDeterminableIsSaidSoInEveryOutputNeverZero) {
  const std::string cap = sim("static30.cap", {"--profile", "static", "--duration", "30"});
  const std::string res = path("allan.yaml"), kal = path("imu.yaml"), iu = path("imu_utils.yaml");
  const CliRun r = run({"allan", cap, "--result", res, "--kalibr", kal, "--imu-utils", iu});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 30 s cannot tell a bias random walk: every output says so, with its upper bound.
  EXPECT_TRUE(has(r.output, "K not determinable (upper bound")) << r.output;
  const std::string a = read_text(res), k = read_text(kal), u = read_text(iu);
  EXPECT_TRUE(has(a, "determinable: false")) << a;
  EXPECT_TRUE(has(a, "value: null")) << a;
  EXPECT_TRUE(has(a, "upper_bound:")) << a;
  EXPECT_TRUE(has(k, "gyroscope_random_walk:")) << k;
  std::istringstream kl(k);
  for (std::string line; std::getline(kl, line);)
    if (line.rfind("accelerometer_random_walk:", 0) == 0 || line.rfind("gyroscope_random_walk:", 0) == 0) {
      EXPECT_TRUE(has(line, "# not determinable: upper bound")) << line;
    }
  std::istringstream ul(u);
  int w_lines = 0;
  for (std::string line; std::getline(ul, line);)
    if (has(line, "_w: ") && line[0] != '#' && !has(line, "unit:")) {
      ++w_lines;
      EXPECT_TRUE(has(line, "# not determinable: upper bound")) << line;
    }
  EXPECT_EQ(w_lines, 8) << u;  // avg and x, y, z of two triads
  for (const std::string* text : {&k, &u}) EXPECT_FALSE(has(*text, " 0.000000e+00")) << *text;
}

TEST_F(CliRules, Rule7AllanOfAMovingSensorIsRefusedOrFlagged) {
  const std::string cap = sim("mp.cap", {"--profile", "multi-pose"});
  CliRun r = run({"allan", cap, "--result", path("allan.yaml")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "the sensor moved in")) << r.output;
  EXPECT_TRUE(has(r.output, "--allow-motion")) << r.output;
  EXPECT_FALSE(fs::exists(path("allan.yaml")));
  // A still recording passes the check and says so.
  const std::string still = sim("static30.cap", {"--profile", "static", "--duration", "30"});
  r = run({"allan", still, "--result", path("still.yaml")});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(read_text(path("still.yaml")), "motion: \"none")) << read_text(path("still.yaml"));
  // The same recording turned at 0.05 rad/s (2.9 deg/s) for 2 s: refused; with --allow-motion analysed, and every file
  // says it.
  ASSERT_EQ(run({"replay", still, "--csv", path("still.csv")}).exit_code, 0);
  {
    std::ofstream f(path("turned.csv"));
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    for (const CsvRow& s : read_euroc(path("still.csv"))) {
      const bool turning = s.t_ns > 10'000'000'000 && s.t_ns < 12'000'000'000;
      f << s.t_ns << "," << s.gyr[0] << "," << s.gyr[1] << "," << s.gyr[2] + (turning ? 0.05 : 0.0) << "," << s.acc[0]
        << "," << s.acc[1] << "," << s.acc[2] << "\n";
    }
  }
  r = run({"allan", path("turned.csv"), "--format", "euroc"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "the sensor moved in 2 of 30 s (t = 10..11 s); largest: gyr_z 2.8")) << r.output;
  r = run({"allan", path("turned.csv"), "--format", "euroc", "--allow-motion", "--result", path("allan.yaml"),
           "--kalibr", path("imu.yaml"), "--imu-utils", path("iu.yaml")});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "warning:")) << r.output;
  EXPECT_TRUE(has(read_text(path("allan.yaml")), "motion: \"MOVED in 2 of 30")) << read_text(path("allan.yaml"));
  for (const char* f : {"imu.yaml", "iu.yaml"})
    EXPECT_TRUE(has(read_text(path(f)), "# WARNING: the sensor moved")) << read_text(path(f));
}

TEST_F(CliRules, Rule7ACalibrationWhoseResidualsAreFarAboveTheNoiseFails) {
  const auto rows = multi_pose_rows();
  // The gyro's scale changes by 20 % half way (as if its range setting changed): no single K fits.
  write_imu_tk(rows, path("acc.txt"), path("gyr.txt"), micro, [](double t, double* w) {
    if (t > 150)
      for (int i = 0; i < 3; ++i) w[i] *= 1.2;
  });
  CliRun r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr.txt"), "--format", "imu_tk",
                  "-o", path("cal.yaml")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "gyroscope residuals are")) << r.output;
  EXPECT_TRUE(has(r.output, "times the sensor's white noise")) << r.output;
  EXPECT_FALSE(fs::exists(path("cal.yaml")));
  // Reference mode (imu_tk's behaviour) writes what imu_tk would, says why not to trust it there, and exits 1. Its
  // gyro bias is the initial still period's: a bias that moves after it does not fit.
  write_imu_tk(rows, path("acc.txt"), path("gyr2.txt"), micro, [](double t, double* w) {
    if (t > 60) w[0] += 0.02;
  });
  r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr2.txt"), "--format", "imu_tk",
           "--reference-mode", "-o", path("ref.yaml")});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "the result is written but not to be trusted: gyroscope residuals are")) << r.output;
  ASSERT_TRUE(fs::exists(path("ref.yaml")));
  EXPECT_TRUE(has(read_text(path("ref.yaml")), "not to be trusted")) << read_text(path("ref.yaml"));
  // The unmodified recording calibrates (the check leaves a good calibration alone).
  write_imu_tk(rows, path("acc.txt"), path("gyr3.txt"), micro);
  r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr3.txt"), "--format", "imu_tk"});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "residual RMS / white noise: accelerometer")) << r.output;
}

// ---------------- rule 8: real timestamps ----------------

TEST_F(CliRules, Rule8RepeatedTimestampsAreAcceptedOnlyAStepBackIsRefused) {
  const auto rows = multi_pose_rows();
  // A logger printing 100 Hz times to 20 ms: every other time repeats.
  write_imu_tk(rows, path("acc.txt"), path("gyr.txt"), [](double t) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", 0.02 * static_cast<double>(static_cast<long long>(t / 0.02 + 1e-9)));
    return std::string(b);
  });
  CliRun r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr.txt"), "--format", "imu_tk"});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "timestamps repeat the previous one")) << r.output;
  // Allan on an EuRoC file whose times repeat (printed to 20 ms): accepted, rate the mean step.
  {
    std::ofstream f(path("rep.csv"));
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    const std::string still = sim("static30.cap", {"--profile", "static", "--duration", "30"});
    ASSERT_EQ(run({"replay", still, "--csv", path("still.csv")}).exit_code, 0);
    for (const CsvRow& s : read_euroc(path("still.csv")))
      f << (s.t_ns / 20'000'000) * 20'000'000 << "," << s.gyr[0] << "," << s.gyr[1] << "," << s.gyr[2] << ","
        << s.acc[0] << "," << s.acc[1] << "," << s.acc[2] << "\n";
  }
  r = run({"allan", path("rep.csv"), "--format", "euroc"});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "timestamps repeat the previous one")) << r.output;
  EXPECT_TRUE(has(r.output, "at 100 Hz")) << r.output;
  // A step back is refused, naming the line.
  {
    std::ofstream a(path("back_acc.txt")), g(path("back_gyr.txt"));
    for (int i = 0; i < 40; ++i) {
      const double t = i == 20 ? 0.15 : 0.01 * i;
      a << t << " 0 0 9.81\n";
      g << t << " 0 0 0\n";
    }
  }
  r = run({"calib", "multi-pose", "--acc", path("back_acc.txt"), "--gyro", path("back_gyr.txt"), "--format", "imu_tk"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "line 21: time goes backwards")) << r.output;
}

// ---------------- progress and noise ----------------

TEST_F(CliRules, MultiPoseShowsProgressOnATerminalAndNoSolverLogUnlessVerbose) {
  const auto rows = multi_pose_rows();
  write_imu_tk(rows, path("acc.txt"), path("gyr.txt"), micro);
  CliRun r =
      run_on_tty({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr.txt"), "--format", "imu_tk"});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "\rimurt calib multi-pose: accelerometer: threshold k = ")) << r.output;
  EXPECT_TRUE(has(r.output, "\rimurt calib multi-pose: gyroscope")) << r.output;
  // Not on a pipe, nor with --quiet.
  EXPECT_FALSE(has(
      run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr.txt"), "--format", "imu_tk"}).output,
      "threshold k = 2 (2.."));
  r = run_on_tty(
      {"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr.txt"), "--format", "imu_tk", "--quiet"});
  EXPECT_FALSE(has(r.output, "\rimurt calib multi-pose:")) << r.output;

  // A gyro value that overflows the solver's arithmetic (counts of unknown scale cannot be range-checked): Ceres
  // complains through glog, which must not reach the terminal unless asked.
  write_imu_tk(rows, path("acc.txt"), path("gyr_inf.txt"), micro, [](double t, double* w) {
    if (t > 119.985 && t < 119.995) w[0] = 1e300;
  });
  r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr_inf.txt"), "--format", "imu_tk"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "imurt calib multi-pose: error: gyroscope solver failed")) << r.output;
  EXPECT_FALSE(has(r.output, "Error in evaluating the ResidualBlock")) << r.output;
  EXPECT_FALSE(has(r.output, "InitGoogleLogging")) << r.output;
  r = run({"calib", "multi-pose", "--acc", path("acc.txt"), "--gyro", path("gyr_inf.txt"), "--format", "imu_tk",
           "--verbose"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "Error in evaluating the ResidualBlock")) << r.output;
}

}  // namespace
