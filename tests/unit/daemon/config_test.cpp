// imurtd's configuration: the values read, and each error naming source:line:column and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "imurt/calib_file/calib_file.hpp"
#include "imurt/daemon/config.hpp"
#include "temp_files.hpp"

using namespace imurt;

namespace {

std::string error_of(const std::string& yaml) {
  const auto c = daemon::parse_config(yaml, "cfg.yaml");
  return c ? std::string("(accepted)") : c.error().message;
}

}  // namespace

TEST(DaemonConfig, ReadsEveryKey) {
  const auto c = daemon::parse_config(R"(imus:
  - port: /dev/imu
    rate: 400
    baud: 460800
    namespace: robot/imu_front
    frame_id: imu_front_link
    rt_priority: 70
    cpu: 1
    threads: 2
    read_period_ms: 5
    live_allan: false
    recording: {directory: /tmp, max_file_bytes: 10000, max_file_seconds: 60, max_files: 5}
    noise: {gyro: [1.0e-4, 2.0e-4, 3.0e-4], accel: [1.0e-3, 2.0e-3, 3.0e-3]}
    outputs: [quaternion, mag, temperature]
  - port: /dev/ttyUSB1
    namespace: imu_rear
publication: {domain_id: 7, network: eth0, depth: 20}
socket: /tmp/x.sock
)",
                                      "cfg.yaml");
  ASSERT_TRUE(c) << c.error().message;
  ASSERT_EQ(c->imus.size(), 2u);
  const daemon::ImuConfig& a = c->imus[0];
  EXPECT_EQ(a.key, "imus[0]");
  EXPECT_EQ(a.port, "/dev/imu");
  EXPECT_EQ(a.rate_hz, 400u);
  EXPECT_EQ(a.baud, 460800u);
  EXPECT_EQ(a.ros_namespace, "robot/imu_front");
  EXPECT_EQ(a.frame_id, "imu_front_link");
  EXPECT_EQ(a.rt_priority, 70);
  EXPECT_EQ(a.cpu, 1);
  EXPECT_EQ(a.threads, 2);
  EXPECT_EQ(a.read_period_ms, 5u);
  EXPECT_FALSE(a.live_allan);
  EXPECT_EQ(a.recording.directory, "/tmp");
  EXPECT_EQ(a.recording.max_file_bytes, 10000u);
  EXPECT_EQ(a.recording.max_file_seconds, 60.0);
  EXPECT_EQ(a.recording.max_files, 5u);
  ASSERT_TRUE(a.noise.has_value());
  EXPECT_DOUBLE_EQ(a.noise->gyro[1], 2.0e-4);
  EXPECT_DOUBLE_EQ(a.noise->accel[2], 3.0e-3);
  EXPECT_TRUE(a.outputs.quaternion);
  EXPECT_TRUE(a.outputs.mag);
  EXPECT_FALSE(a.outputs.mag_raw);
  EXPECT_TRUE(a.outputs.temperature);
  const daemon::ImuConfig& b = c->imus[1];
  EXPECT_FALSE(b.outputs.any()) << "default: data_raw only";
  EXPECT_EQ(b.rate_hz, 100u);  // documented defaults
  EXPECT_EQ(b.frame_id, "imu_link");
  EXPECT_EQ(b.rt_priority, 80);
  EXPECT_EQ(b.cpu, -1);
  EXPECT_EQ(b.threads, 1);
  EXPECT_EQ(b.read_period_ms, 0u);
  EXPECT_FALSE(b.noise.has_value());
  EXPECT_TRUE(b.recording.directory.empty());
  EXPECT_EQ(c->dds.domain_id, 7);
  EXPECT_EQ(c->dds.network, "eth0");
  EXPECT_EQ(c->dds.depth, 20u);
  EXPECT_EQ(c->socket_path, "/tmp/x.sock");
}

TEST(DaemonConfig, DefaultsAreLoopbackAndTheRosDomain) {
  const auto c = daemon::parse_config("imus:\n  - port: /dev/imu\n", "cfg.yaml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->dds.network, "loopback");
  EXPECT_EQ(c->dds.domain_id, -1);
  EXPECT_EQ(c->imus[0].ros_namespace, "imu");
  EXPECT_EQ(c->socket_path, "/run/imurt/imurt.sock");
}

TEST(DaemonConfig, ErrorsNameFileLineColumnAndKey) {
  struct Case {
    const char* yaml;
    const char* starts_with;  // file:line:column: key: what
  };
  const Case cases[] = {
      {"imus:\n  - port: /dev/imu\n    rat: 100\n", "cfg.yaml:3:5: imus[0].rat: unknown key"},
      {"imus:\n  - rate: 100\n", "cfg.yaml:2:5: imus[0].port: expected the serial port"},
      {"imus:\n  - port: /dev/imu\n    rate: 5000\n", "cfg.yaml:3:11: imus[0].rate:"},
      {"imus:\n  - port: /dev/imu\n    rate: 0\n",
       "cfg.yaml:3:11: imus[0].rate: '0': expected a stream rate in Hz in [1, 1000]"},
      {"imus: []\n", "cfg.yaml:1:7: imus: expected a sequence of one or more IMUs"},
      {"publication: {network: loopback}\n", "cfg.yaml:1:1: imus: missing"},
      {"imus:\n  - port: /dev/a\n  - port: /dev/b\n    namespace: imu\n",
       "cfg.yaml:4:16: imus[1].namespace: 'imu' is used by another IMU"},
      {"imus:\n  - port: /dev/a\n    namespace: 1imu\n",
       "cfg.yaml:3:16: imus[0].namespace: '1imu': expected a ROS name"},
      {"imus:\n  - can: can0\n", "cfg.yaml:2:10: imus[0].can: CAN interfaces are not supported yet"},
      {"imus:\n  - port: /dev/a\n    noise: {gyro: [.nan, 1, 1], accel: [1, 1, 1]}\n",
       "cfg.yaml:3:20: imus[0].noise.gyro[0]: expected a finite number, got '.nan'"},
      {"imus:\n  - port: /dev/a\n    noise: {gyro: [-1, 1, 1], accel: [1, 1, 1]}\n",
       "cfg.yaml:3:20: imus[0].noise.gyro[0]: '-1': expected a white-noise density in rad/s/sqrt(Hz) in [1e-9, 1]"},
      {"imus:\n  - port: /dev/a\n    threads: 3\n", "cfg.yaml:3:14: imus[0].threads:"},
      {"imus:\n  - port: /dev/a\n    read_period_ms: 101\n", "cfg.yaml:3:21: imus[0].read_period_ms:"},
      {"imus:\n  - port: /dev/a\n    read_period_ms: -1\n", "cfg.yaml:3:21: imus[0].read_period_ms:"},
      {"imus:\n  - port: /dev/a\n    threads: 0\n",
       "cfg.yaml:3:14: imus[0].threads: '0': expected a thread count in [1, 2]"},
      {"imus:\n  - port: /dev/a\npublication: {domain_id: 300}\n", "cfg.yaml:3:26: publication.domain_id:"},
      {"imus:\n  - port: /dev/a\npublication: {network: \"a<b\"}\n",
       "cfg.yaml:3:24: publication.network: expected loopback, auto"},
      {"imus:\n  - port: /dev/a\nsockets: /x\n", "cfg.yaml:3:1: sockets: unknown key"},
      {"imus:\n  - port: /dev/a\n    recording: {directory: /nonexistent/rec}\n",
       "cfg.yaml:3:16: imus[0].recording: directory /nonexistent/rec does not exist"},
      {"imus:\n  - port: /dev/a\n    recording: {directory: /tmp, max_files: 0}\n",
       "cfg.yaml:3:45: imus[0].recording.max_files: '0': expected a file count in [1, 100000]"},
      {"imus:\n  - port: /dev/a\n    recording: {max_files: 3}\n",
       "cfg.yaml:3:16: imus[0].recording.directory: missing"},
      {"imus:\n  - port: /dev/a\n    outputs: [quaternion, euler]\n",
       "cfg.yaml:3:27: imus[0].outputs[1]: 'euler': expected one of quaternion, mag, mag_raw, temperature"},
      {"imus:\n  - port: /dev/a\n    outputs: [mag, mag]\n",
       "cfg.yaml:3:20: imus[0].outputs[1]: 'mag' is listed twice"},
      {"imus:\n  - port: /dev/a\n    outputs: [mag_raw, mag]\n",
       "cfg.yaml:3:24: imus[0].outputs[1]: mag and mag_raw both feed the mag topic"},
      {"imus:\n  - port: /dev/a\n    outputs: quaternion\n",
       "cfg.yaml:3:14: imus[0].outputs: expected a sequence of quaternion, mag, mag_raw, temperature"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.yaml);
    EXPECT_EQ(e.rfind(c.starts_with, 0), 0u) << c.yaml << "\n-> " << e;
  }
}

TEST(DaemonConfig, ACalibrationFileIsLoadedAndItsErrorNamedAtTheKey) {
  const std::string missing = error_of("imus:\n  - port: /dev/a\n    calibration: /nonexistent/cal.yaml\n");
  EXPECT_EQ(missing.rfind("cfg.yaml:3:18: imus[0].calibration: /nonexistent/cal.yaml", 0), 0u) << missing;
  // A file with a NaN: the calibration's own file:line:key inside the configuration's.
  const std::string path = test::temp_path("unit_daemon_config", "bad_cal.yaml");
  test::write_text(path,
                   "imurt_calibration: 1\nconvention: \"a = T K (raw - b)\"\ndate: 2026-12-01T00:00:00Z\n"
                   "method: six-face\naccelerometer:\n  raw_unit: m/s^2\n"
                   "  output_unit: m/s^2\n  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n  K: [1, .nan, 1]\n"
                   "  b: [0, 0, 0]\n");
  const std::string bad = error_of("imus:\n  - port: /dev/a\n    calibration: " + path + "\n");
  EXPECT_EQ(bad.rfind("cfg.yaml:3:18: imus[0].calibration: " + path + ":9:", 0), 0u) << bad;
  EXPECT_NE(bad.find("accelerometer.K"), std::string::npos) << bad;
}

// The installed example stays valid (its calibration file is the robot's: left out here).
TEST(DaemonConfig, TheExampleConfigurationIsValid) {
  std::ifstream f(std::string(IMURT_SOURCE_DIR) + "/tools/imurtd/imurtd.example.yaml");
  std::string text, line;
  while (std::getline(f, line))
    if (line.find("calibration:") == std::string::npos) text += line + "\n";
  ASSERT_FALSE(text.empty());
  const auto c = daemon::parse_config(text, "imurtd.example.yaml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->dds.network, "loopback");
  ASSERT_EQ(c->imus.size(), 1u);
  EXPECT_TRUE(c->imus[0].noise.has_value());
}

TEST(DaemonConfig, LoadConfigNamesAMissingFile) {
  const auto c = daemon::load_config("/nonexistent/imurtd.yaml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().message.rfind("/nonexistent/imurtd.yaml: cannot open for reading", 0), 0u) << c.error().message;
}

TEST(DaemonConfig, TheCommandLineFormIsValidatedWithTheFlagNamed) {
  daemon::DaemonConfig c;
  c.source = "command line";
  daemon::ImuConfig imu;
  imu.key = "command line";
  imu.port = "/dev/imu";
  imu.rate_hz = 2000;
  c.imus.push_back(imu);
  const Status s = daemon::validate(c);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, "command line rate: '2000': expected a stream rate in Hz in [1, 1000]");
  c.imus[0].rate_hz = 100;
  EXPECT_TRUE(daemon::validate(c));
}

// What SIGHUP cannot apply to a running IMU is named by key; calibration, noise and frame id are not in the list.
TEST(DaemonConfig, KeysNeedingARestartAreNamedAndTheLiveOnesAreNot) {
  daemon::ImuConfig a;
  a.port = "/dev/imu";
  daemon::ImuConfig b = a;
  b.calibration = "/etc/imurt/ig1.yaml";
  b.frame_id = "other_link";
  b.noise = daemon::NoiseDensity{{1e-4, 1e-4, 1e-4}, {1e-3, 1e-3, 1e-3}};
  b.key = "imus[3]";
  EXPECT_TRUE(daemon::keys_needing_restart(a, b).empty());
  EXPECT_FALSE(daemon::same_noise(a.noise, b.noise));
  EXPECT_TRUE(daemon::same_noise(b.noise, b.noise));
  b.rate_hz = 200;
  b.port = "/dev/ttyUSB1";
  b.outputs.mag = true;
  b.recording.max_files = 3;
  b.threads = 2;
  EXPECT_EQ(daemon::keys_needing_restart(a, b),
            (std::vector<std::string>{"port", "rate", "threads", "recording", "outputs"}));
  daemon::DaemonConfig ca, cb;
  EXPECT_TRUE(daemon::keys_needing_restart(ca, cb).empty());
  cb.dds.depth = 10;
  cb.socket_path = "";
  EXPECT_EQ(daemon::keys_needing_restart(ca, cb), (std::vector<std::string>{"publication", "socket"}));
}
