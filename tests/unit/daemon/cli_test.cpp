// imurtd as a child process: --check-config and bad configurations (exit 1, file:line:key on stderr, nothing
// started: no DDS participant is created before the configuration is valid, so these runs send nothing).
#include <gtest/gtest.h>

#include <string>

#include "sim_process.hpp"
#include "temp_files.hpp"

using namespace imurt;

namespace {

struct Outcome {
  int code = -1;
  std::string out, err;
};

Outcome run_imurtd(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {IMURTD};
  argv.insert(argv.end(), args.begin(), args.end());
  test::Process p;
  Outcome r;
  if (!p.start(argv, test::Stderr::kPipe)) return r;
  r.code = p.wait(30000);
  r.out = p.out();
  r.err = p.err();
  return r;
}

}  // namespace

TEST(DaemonCli, CheckConfigAcceptsAValidFile) {
  const std::string path = test::temp_path("unit_daemon_cli", "good.yaml");
  test::write_text(path, "imus:\n  - port: /dev/imu0\n  - port: /dev/imu1\n    namespace: imu1\n");
  const Outcome r = run_imurtd({"--check-config", path});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, path + ": valid (2 IMUs)\n");
}

TEST(DaemonCli, ABadConfigurationExitsOneNamingFileLineAndKey) {
  const std::string path = test::temp_path("unit_daemon_cli", "bad.yaml");
  test::write_text(path, "imus:\n  - port: /dev/imu0\n    frame: x\n");
  for (const char* flag : {"--check-config", "--config"}) {
    const Outcome r = run_imurtd({flag, path});
    EXPECT_EQ(r.code, 1) << flag;
    EXPECT_EQ(r.err.rfind("imurtd: error: " + path + ":3:5: imus[0].frame: unknown key", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find("DDS"), std::string::npos) << "nothing may start before the configuration is valid";
  }
}

TEST(DaemonCli, TheOneImuFormChecksItsFlags) {
  const Outcome r = run_imurtd({"--port", "/dev/imu0", "--rate", "0"});
  EXPECT_EQ(r.code, 2);  // a range the parser checks: usage (docs/errors.md)
  EXPECT_EQ(r.err, "imurtd: error: --rate '0': expected a stream rate in Hz in [1, 1000] (imurtd --help)\n");
  const Outcome euler = run_imurtd({"--port", "/dev/imu0", "--outputs", "quaternion,euler"});
  EXPECT_EQ(euler.code, 1);
  EXPECT_EQ(euler.err,
            "imurtd: error: command line outputs: 'euler': expected one of quaternion, mag, mag_raw, temperature\n");
  const Outcome none = run_imurtd({});
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("expected --config FILE"), std::string::npos) << none.err;
}

TEST(DaemonCli, AnUnknownOptionIsAUsageErrorExitingTwo) {
  const Outcome r = run_imurtd({"--prot", "/dev/imu0"});
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("imurtd: error: unknown option --prot (imurtd --help)", 0), 0u) << r.err;
}
