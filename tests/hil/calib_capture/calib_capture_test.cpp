// hil: `imurt calib capture` against `imurt sim --pty` as real child processes, at a small sped-up scale:
// the guided capture must follow the simulated user through the protocol, write the capture, and (six-face) a
// calibration close to the simulator's ground truth.
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/readers/readers.hpp"
#include "sim_process.hpp"
#include "temp_files.hpp"

using namespace imurt;

namespace {

std::string tmp_dir() {
  std::string d = std::string(IMURT_BINARY_DIR) + "/hil_calib_capture_" + std::to_string(::getpid());
  ::mkdir(d.c_str(), 0755);
  return d;
}

using imurt::test::write_text;

Eigen::Vector3d vec3(const YAML::Node& n) {
  return {n[0].as<double>(), n[1].as<double>(), n[2].as<double>()};
}

// Starts `imurt sim --pty` with sim_args, runs `imurt calib capture --port <its pty>` with cap_args against it, then
// stops the simulator; rc and out are the capture's exit code and its merged output.
void run_capture(const std::vector<std::string>& sim_args, const std::vector<std::string>& cap_args, int& rc,
                 std::string& out) {
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(sim_args)) << sim.first_line();
  ASSERT_EQ(sim.pty().rfind("/dev/pts/", 0), 0u) << sim.first_line();
  std::vector<std::string> argv{IMURT_CLI, "calib", "capture", "--port", sim.pty()};
  argv.insert(argv.end(), cap_args.begin(), cap_args.end());
  test::Process cap;
  ASSERT_TRUE(cap.start(argv, test::Stderr::kMerge));
  rc = cap.wait(50000);
  out = cap.out();
  sim.stop();
}

// Reading options for the capture file at path.
readers::ReadOptions capture_options(const std::string& path) {
  readers::ReadOptions ro;
  ro.format = readers::InputFormat::kCapture;
  ro.acc_path = path;
  return ro;
}

}  // namespace

TEST(CalibCaptureHil, SixFaceAgainstTheSimulator) {
  const std::string dir = tmp_dir();
  const std::string cfg = dir + "/six.yaml", params = dir + "/truth.yaml", prefix = dir + "/six";
  // 6 faces x 3 s still + 5 rotations x 1 s = 23 s of (real-time) simulated protocol.
  write_text(cfg, "profile: {type: six-face, face_hold_s: 3.0, rotation_s: 1.0}\n");
  int rc = -1;
  std::string out;
  ASSERT_NO_FATAL_FAILURE(run_capture(
      {"--config", cfg, "--params", params, "--seed", "5", "--duration", "40"},
      {"--method", "six-face", "-o", prefix, "--init-static", "1.5", "--hold", "2", "--max-minutes", "1"}, rc, out));
  ASSERT_EQ(rc, 0) << out;
  // It told the user what to do, in order, and saw every face.
  EXPECT_NE(out.find("Place axis -X up"), std::string::npos) << out;
  EXPECT_NE(out.find("face -Z up captured (6 of 6"), std::string::npos) << out;
  EXPECT_NE(out.find("Done: all 6 faces captured"), std::string::npos) << out;
  // The capture reads back.
  const readers::ReadOptions ro = capture_options(prefix + ".cap");
  std::string err;
  readers::ReadStats st;
  const auto rec = readers::read_recording(ro, &st);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_GT(rec->t_ns.size(), 1500u);
  EXPECT_EQ(st.frames_bad, 0u);
  // The calibration is close to the simulator's truth (short holds: loose bounds).
  const auto file = calib_file::load_calibration_file(prefix + ".yaml");
  ASSERT_TRUE(file.has_value()) << file.error().message;
  EXPECT_EQ(file->method, "six-face");
  EXPECT_EQ(file->device.model, "LPMS-IG1-SIM");
  ASSERT_TRUE(file->acc.has_value());
  const YAML::Node truth = YAML::LoadFile(params);
  const Eigen::Vector3d K = vec3(truth["acc"]["K"]), b = vec3(truth["acc"]["b"]);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(file->acc->model.K(i), K(i), 2e-3) << i;
    EXPECT_NEAR(file->acc->model.b(i), b(i), 0.05) << i;
  }
  const auto cal = calib_file::load_calibration(prefix + ".yaml");
  EXPECT_TRUE(cal.has_value()) << (cal ? "" : cal.error().message);
}

TEST(CalibCaptureHil, MultiPoseGuidanceAndCapture) {
  const std::string dir = tmp_dir();
  const std::string cfg = dir + "/multi.yaml", prefix = dir + "/multi";
  // 3 s rest, then attitudes held 2.5-3 s with 0.8-1.2 s moves; the capture stops after 4 poses (~17 s).
  write_text(cfg,
             "profile: {type: multi-pose, initial_static_s: 3.0, poses: 8, hold_min_s: 2.5, hold_max_s: 3.0, "
             "move_min_s: 0.8, move_max_s: 1.2}\n");
  int rc = -1;
  std::string out;
  ASSERT_NO_FATAL_FAILURE(run_capture({"--config", cfg, "--seed", "11", "--duration", "40"},
                                      {"--method", "multi-pose", "-o", prefix, "--init-static", "2.5", "--hold", "1.6",
                                       "--poses", "4", "--no-calibrate", "--max-minutes", "1"},
                                      rc, out));
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("keep it perfectly still for 2.5 s"), std::string::npos) << out;
  EXPECT_NE(out.find("initial rest done"), std::string::npos) << out;
  EXPECT_NE(out.find("Rotate to a new attitude and hold still for 1.6 s: 1 of ~4 done"), std::string::npos) << out;
  EXPECT_NE(out.find("pose 4 of ~4 captured"), std::string::npos) << out;
  EXPECT_NE(out.find("capture only"), std::string::npos) << out;
  std::ifstream f(prefix + ".cap", std::ios::binary);
  EXPECT_TRUE(f.good());
  const readers::ReadOptions ro = capture_options(prefix + ".cap");
  const auto rec = readers::read_recording(ro);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_GT(rec->t_ns.size(), 1000u);
  EXPECT_FALSE(rec->gyr.empty());
}
