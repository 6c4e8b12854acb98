// Input-taking commands (allan, replay, calib six-face / multi-pose) on a missing or unreadable input: the message
// names the file and the reason (errno text) and the exit code is non-zero.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using imurt::test::CliRun;

CliRun run(const std::vector<std::string>& args) {
  return imurt::test::run_cli(args);
}

class CliInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("imurt_cli_inputs_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "a_directory");
    std::ofstream(dir_ / "acc.txt") << "0 0 0 9.81\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  std::string missing() const { return path("no_such_file.csv"); }
  std::string directory() const { return path("a_directory"); }
  std::string existing() const { return path("acc.txt"); }

  // Non-zero exit, and the output names the file and the reason.
  static void expect_named(const CliRun& r, const std::string& file, const std::string& reason) {
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << "no '" << file << "' in: " << r.output;
    EXPECT_NE(r.output.find(reason), std::string::npos) << "no '" << reason << "' in: " << r.output;
  }

 private:
  fs::path dir_;
};

const char* kNoEnt = "No such file or directory";
const char* kIsDir = "Is a directory";

TEST_F(CliInputs, Allan) {
  expect_named(run({"allan", missing()}), missing(), kNoEnt);
  expect_named(run({"allan", directory()}), directory(), kIsDir);
  expect_named(run({"allan", missing(), "--format", "euroc"}), missing(), kNoEnt);
  expect_named(run({"allan", existing(), "--format", "imu_tk", "--gyr", missing()}), missing(), kNoEnt);
}

// The Allan tau grid is the accumulator's precondition (allan::check_grid); its one user-facing field is refused at
// the flag (a usage error, exit 2), naming it and the range, before any file is read.
TEST_F(CliInputs, AllanPointsPerDecadeOutsideItsRange) {
  for (const char* v : {"0", "1001"}) {
    const CliRun r = run({"allan", existing(), "--format", "imu_tk", "--points-per-decade", v});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--points-per-decade '" + std::string(v) + "': expected a tau grid density in [1, 1000]"),
              std::string::npos)
        << r.output;
  }
}

TEST_F(CliInputs, Replay) {
  expect_named(run({"replay", missing()}), missing(), kNoEnt);
  expect_named(run({"replay", directory()}), directory(), kIsDir);
  // An output that cannot be created is named too.
  const std::string dump = path("dump.bin");
  ASSERT_EQ(run({"sim", "--out", dump, "--duration", "0.05"}).exit_code, 0);
  const std::string out = path("no_such_dir/out.csv");
  expect_named(run({"replay", dump, "--mask", "1080D", "--precision", "32", "--csv", out}), out, kNoEnt);
}

TEST_F(CliInputs, CalibMultiPose) {
  expect_named(run({"calib", "multi-pose", "--acc", missing()}), missing(), kNoEnt);
  expect_named(run({"calib", "multi-pose", "--acc", directory(), "--format", "euroc"}), directory(), kIsDir);
  expect_named(run({"calib", "multi-pose", "--acc", existing(), "--format", "imu_tk", "--gyro", missing()}), missing(),
               kNoEnt);
}

// --acc-bias-knots end to end: a simulated multi-pose record (sim -> replay -> calib), the setting written to the
// calibration file as asked and as fitted; bad values refused at the flag (exit 2), before the recording is read.
TEST_F(CliInputs, CalibMultiPoseAccBiasKnots) {
  const std::string dump = path("mp.bin"), csv = path("mp.csv");
  ASSERT_EQ(run({"sim", "--profile", "multi-pose", "--rate", "100", "--seed", "4", "--out", dump}).exit_code, 0);
  ASSERT_EQ(run({"replay", dump, "--mask", "1080D", "--precision", "32", "--csv", csv}).exit_code, 0);
  auto yaml_of = [&](const std::string& knots) {
    const std::string out = path(("mp_" + knots + ".yaml").c_str());
    const CliRun r =
        run({"calib", "multi-pose", "--acc", csv, "--format", "euroc", "--acc-bias-knots", knots, "-o", out});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ifstream f(out);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  const std::string constant = yaml_of("0");
  EXPECT_NE(constant.find("acc_bias_knots: 0\n"), std::string::npos) << constant;
  EXPECT_NE(constant.find("acc_bias_knot_spacing_s: 0\n"), std::string::npos) << constant;
  const std::string drifting = yaml_of("600");  // longer than the ~240 s record: one interval, a linear drift
  EXPECT_NE(drifting.find("acc_bias_knots: 600\n"), std::string::npos) << drifting;
  EXPECT_EQ(drifting.find("acc_bias_knot_spacing_s: 0\n"), std::string::npos) << drifting;
  for (const char* bad : {"abc", "-5"}) {
    const CliRun r =
        run({"calib", "multi-pose", "--acc", existing(), "--format", "euroc", "--acc-bias-knots=" + std::string(bad)});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--acc-bias-knots '" + std::string(bad) + "': expected auto or seconds in [0, 1000000]"),
              std::string::npos)
        << r.output;
  }
  const CliRun ref = run(
      {"calib", "multi-pose", "--acc", existing(), "--format", "euroc", "--reference-mode", "--acc-bias-knots", "300"});
  EXPECT_EQ(ref.exit_code, 1) << ref.output;
  EXPECT_NE(ref.output.find("default mode"), std::string::npos) << ref.output;
}

// --acc-bias-rw end to end (the random-walk prior on the bias knots): written to the calibration file as given; a
// negative or NaN value refused at the flag (exit 2), the reference mode after parsing (exit 1).
TEST_F(CliInputs, CalibMultiPoseAccBiasRw) {
  const std::string dump = path("rw.bin"), csv = path("rw.csv"), out = path("rw.yaml");
  ASSERT_EQ(run({"sim", "--profile", "multi-pose", "--rate", "100", "--seed", "4", "--out", dump}).exit_code, 0);
  ASSERT_EQ(run({"replay", dump, "--mask", "1080D", "--precision", "32", "--csv", csv}).exit_code, 0);
  const CliRun ok = run({"calib", "multi-pose", "--acc", csv, "--format", "euroc", "--acc-bias-knots", "120",
                         "--acc-bias-rw", "0.0002", "-o", out});
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  std::ifstream f(out);
  const std::string yaml((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(yaml.find("acc_bias_rw_mps2_per_sqrt_s: 0.0002\n"), std::string::npos) << yaml;
  for (const char* bad : {"-1", "nan"}) {
    const CliRun r =
        run({"calib", "multi-pose", "--acc", existing(), "--format", "euroc", "--acc-bias-rw=" + std::string(bad)});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(
        r.output.find("--acc-bias-rw '" + std::string(bad) + "': expected a random walk in m/s^2/sqrt(s) in [0, 1]"),
        std::string::npos)
        << r.output;
  }
  const CliRun ref = run(
      {"calib", "multi-pose", "--acc", existing(), "--format", "euroc", "--reference-mode", "--acc-bias-rw", "2e-4"});
  EXPECT_EQ(ref.exit_code, 1) << ref.output;
  EXPECT_NE(ref.output.find("default mode"), std::string::npos) << ref.output;
}

// imurt sim --face-cycles N repeats the six-face sequence (about N times the samples); 0 is refused at the flag.
TEST_F(CliInputs, SimFaceCycles) {
  auto samples = [&](const char* cycles) {
    const CliRun r = run({"sim", "--profile", "six-face", "--rate", "50", "--seed", "1", "--face-cycles", cycles,
                          "--out", path("faces.bin")});
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return std::stoul(r.output.substr(r.output.find("imurt sim: ") + 11));
  };
  const unsigned long one = samples("1"), two = samples("2");
  EXPECT_GT(two, 2 * one - one / 10) << one << " vs " << two;
  EXPECT_LT(two, 2 * one + one / 10) << one << " vs " << two;
  const CliRun bad = run({"sim", "--profile", "six-face", "--face-cycles", "0", "--out", path("faces0.bin")});
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--face-cycles '0': expected a cycle count in [1, 1000]"), std::string::npos) << bad.output;
}

TEST_F(CliInputs, CalibSixFace) {
  expect_named(run({"calib", "six-face", "--acc", missing()}), missing(), kNoEnt);
  expect_named(run({"calib", "six-face", "--acc", directory()}), directory(), kIsDir);
  expect_named(run({"calib", "six-face", "--gyro", missing(), "--rates", "1"}), missing(), kNoEnt);
}

// Control: an existing file passes the check (the error is then about its content, not about opening it).
TEST_F(CliInputs, ReadableFilePassesTheCheck) {
  const CliRun r = run({"allan", existing()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.output.find("cannot open"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(kNoEnt), std::string::npos) << r.output;
}

}  // namespace

// Rule 9 of docs/errors.md: a command line the parser cannot take exits 2 with one line
// `imurt <command>: error: <what>` that names the unknown word, option or flag and what it expects.
TEST(CliUsage, UsageErrorsExitTwoNamingTheCommandAndTheFlag) {
  struct Case {
    std::vector<std::string> args;
    const char* line;  // the whole first line of the output
  };
  const Case cases[] = {
      {{"siim"},
       "imurt: error: unknown command 'siim' (expected one of: sim, stream, record, replay, ports, calib, allan, echo, "
       "monitor; imurt --help)"},
      {{"calib", "six-fcae"},
       "imurt calib: error: unknown command 'six-fcae' (expected one of: six-face, multi-pose, capture; imurt calib "
       "--help)"},
      {{"allan", "x.cap", "--bogus"}, "imurt allan: error: unknown option --bogus (imurt allan --help)"},
      {{"allan", "--bogus"}, "imurt allan: error: unknown option --bogus (imurt allan --help)"},
      {{"allan"}, "imurt allan: error: INPUT is required (imurt allan --help)"},
      {{"allan", "a", "b"}, "imurt allan: error: unexpected argument b (imurt allan --help)"},
      {{"replay", "x.bin", "--rate", "nan"},
       "imurt replay: error: --rate 'nan': expected a rate in Hz in [1, 1000000] (imurt replay --help)"},
      {{"sim", "--seed", "abc"},
       "imurt sim: error: --seed 'abc': expected a seed in [0, 18446744073709551615] (imurt sim --help)"},
      {{"sim", "--seed=-1"},
       "imurt sim: error: --seed '-1': expected a seed in [0, 18446744073709551615] (imurt sim --help)"},
      {{"calib", "six-face", "--window", "1.5"},
       "imurt calib six-face: error: --window '1.5': expected a window in samples in [11, 100001] (imurt calib "
       "six-face --help)"},
      {{"stream", "--port", "/dev/null", "--latency-timer", "300"},
       "imurt stream: error: --latency-timer '300': expected a latency timer in ms in [0, 255] (imurt stream --help)"},
  };
  for (const Case& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_EQ(r.output.substr(0, r.output.find('\n')), c.line);
  }
  const CliRun help = run({"allan", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("Usage: imurt allan"), std::string::npos) << help.output;
}

// Rules 3-4 of docs/reliability.md on `imurt replay --csv`: a failed run leaves an existing output as it was, a
// successful one replaces it (through a symlink, which stays a link), a full device is a write error (exit 1, the
// path and the reason named), and no temporary is left beside the output.
TEST_F(CliInputs, ReplayReplacesItsOutputOnlyOnSuccessAndReportsWriteErrors) {
  const std::string dump = path("x.bin"), csv = path("out.csv"), link = path("link.csv");
  ASSERT_EQ(run({"sim", "--out", dump, "--duration", "0.05"}).exit_code, 0);
  std::ofstream(csv) << "old\n";
  auto content = [](const std::string& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  const CliRun absent = run({"replay", missing(), "--csv", csv});
  EXPECT_EQ(absent.exit_code, 1) << absent.output;
  EXPECT_EQ(content(csv), "old\n");
  const CliRun bad_cal =
      run({"replay", dump, "--mask", "1080D", "--precision", "32", "--calib", missing(), "--csv", csv});
  EXPECT_EQ(bad_cal.exit_code, 1) << bad_cal.output;
  EXPECT_EQ(content(csv), "old\n");
  const CliRun full = run({"replay", dump, "--mask", "1080D", "--precision", "32", "--csv", "/dev/full"});
  EXPECT_EQ(full.exit_code, 1);
  EXPECT_NE(full.output.find("imurt replay: error: /dev/full: write failed: No space left on device"),
            std::string::npos)
      << full.output;
  fs::create_symlink("out.csv", link);
  const CliRun ok = run({"replay", dump, "--mask", "1080D", "--precision", "32", "--csv", link});
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(content(csv).rfind("#timestamp [ns]", 0), 0u);
  for (const auto& e : fs::directory_iterator(path("")))
    EXPECT_EQ(e.path().filename().string().find(".imurt-"), std::string::npos) << e.path();
}
