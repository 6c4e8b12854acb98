// hil: imurtd as a process on `imurt sim --pty`, its publications read by Cyclone DDS readers in this test (the same
// idlc-generated types). Everything on loopback: the test's participant has its own loopback-only configuration
// (127.0.0.1, no multicast, peer 127.0.0.1), the daemon runs without CYCLONEDDS_URI and must use its loopback-only
// default (checked in its log), both in a domain of this test's own (ROS_DOMAIN_ID from the pid).
// Checked: every sample once and in order (a contiguous run of the simulator's frames, --truth), with the
// calibration applied, strictly increasing stamps near CLOCK_REALTIME, the frame id, covariances N^2 x rate from the
// configuration, orientation_covariance[0] = -1; a best-effort reader gets an ordered subsequence; rt/diagnostics
// carries one status per IMU with the hardware id and every declared counter; sd_notify READY/STATUS/WATCHDOG to a
// fake NOTIFY_SOCKET; SIGTERM exits 0. No timing is asserted: every wait polls with a generous deadline.
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <ros2_msgs.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "imu_checks.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/core/counters.hpp"
#include "imurt/daemon/daemon.hpp"
#include "imurt/pipeline/online_allan.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/ros2/type_hash.hpp"
#include "imurt/session/session.hpp"
#include "sample_calibration.hpp"
#include "sim_process.hpp"
#include "temp_files.hpp"
#include "wire_truth.hpp"

using namespace imurt;
using test::intact_frames;
using test::kLoopbackXml;
using test::match_in_order;
using test::matches;
using test::realtime_ns;
using test::Received;

namespace {

struct DiagSeen {
  int level = -1;
  std::string name, hardware_id, message;
  std::set<std::string> keys;
  std::map<std::string, std::string> values;
};

// The test's side of DDS: a participant in its own loopback-only domain, readers of the daemon's topics.
class Subscriber {
 public:
  explicit Subscriber(std::uint32_t domain) {
    domain_ = dds_create_domain(domain, kLoopbackXml);
    participant_ = dds_create_participant(domain, nullptr, nullptr);
  }
  ~Subscriber() {
    if (participant_ > 0) dds_delete(participant_);
    if (domain_ > 0) dds_delete(domain_);
  }
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;
  [[nodiscard]] bool ok() const { return domain_ > 0 && participant_ > 0; }
  [[nodiscard]] dds_entity_t participant() const { return participant_; }

  /// stuck: a reliable reader with ROS's default QoS (keep last 10) that is never read: a subscriber that stopped
  /// spinning.
  dds_entity_t reader(const dds_topic_descriptor_t* desc, const char* topic, bool reliable, bool stuck = false) {
    const dds_entity_t t = dds_create_topic(participant_, desc, topic, nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    if (stuck) {
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
    } else if (reliable) {
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    } else {
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);  // rclcpp::SensorDataQoS
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 5);
    }
    const dds_entity_t r = dds_create_reader(participant_, t, q, nullptr);
    dds_delete_qos(q);
    return r;
  }

 private:
  dds_entity_t domain_ = 0, participant_ = 0;
};

// Takes every sample the reader holds, fn(const Msg&) for each one with data.
template <class Msg, class Fn>
void take_all(dds_entity_t reader, Fn&& fn) {
  for (;;) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const dds_return_t n = dds_take(reader, samples, infos, 64, 64);
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i)
      if (infos[i].valid_data) fn(*static_cast<const Msg*>(samples[i]));
    dds_return_loan(reader, samples, n);
  }
}

void take_imu(dds_entity_t reader, std::vector<Received>& out) {
  take_all<sensor_msgs_msg_dds__Imu_>(reader, [&](const sensor_msgs_msg_dds__Imu_& m) {
    Received r;
    r.stamp = static_cast<std::int64_t>(m.header.stamp.sec) * 1'000'000'000LL + m.header.stamp.nanosec;
    r.frame_id = m.header.frame_id;
    r.gyr[0] = m.angular_velocity.x, r.gyr[1] = m.angular_velocity.y, r.gyr[2] = m.angular_velocity.z;
    r.acc[0] = m.linear_acceleration.x, r.acc[1] = m.linear_acceleration.y, r.acc[2] = m.linear_acceleration.z;
    std::copy(std::begin(m.angular_velocity_covariance), std::end(m.angular_velocity_covariance), r.gyr_cov);
    std::copy(std::begin(m.linear_acceleration_covariance), std::end(m.linear_acceleration_covariance), r.acc_cov);
    r.ori_cov0 = m.orientation_covariance[0];
    r.ori[0] = m.orientation.x, r.ori[1] = m.orientation.y, r.ori[2] = m.orientation.z, r.ori[3] = m.orientation.w;
    std::copy(std::begin(m.orientation_covariance), std::end(m.orientation_covariance), r.ori_cov);
    out.push_back(r);
  });
}

// One sensor_msgs/MagneticField or Temperature as received: stamp, frame id, values.
struct ReceivedAux {
  std::int64_t stamp = 0;
  std::string frame_id;
  double v[3]{};
  double cov[9]{};
};

std::int64_t stamp_of(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000LL + t.nanosec;
}

void take_mag(dds_entity_t reader, std::vector<ReceivedAux>& out) {
  take_all<sensor_msgs_msg_dds__MagneticField_>(reader, [&](const sensor_msgs_msg_dds__MagneticField_& m) {
    ReceivedAux r;
    r.stamp = stamp_of(m.header.stamp);
    r.frame_id = m.header.frame_id;
    r.v[0] = m.magnetic_field.x, r.v[1] = m.magnetic_field.y, r.v[2] = m.magnetic_field.z;
    std::copy(std::begin(m.magnetic_field_covariance), std::end(m.magnetic_field_covariance), r.cov);
    out.push_back(r);
  });
}

void take_temperature(dds_entity_t reader, std::vector<ReceivedAux>& out) {
  take_all<sensor_msgs_msg_dds__Temperature_>(reader, [&](const sensor_msgs_msg_dds__Temperature_& m) {
    ReceivedAux r;
    r.stamp = stamp_of(m.header.stamp);
    r.frame_id = m.header.frame_id;
    r.v[0] = m.temperature;
    r.cov[0] = m.variance;
    out.push_back(r);
  });
}

// The daemon's publications as DDS discovery shows them: "topic USER_DATA" per writer (polled up to ~1 s, until
// `want` were seen).
std::set<std::string> discovered_writers(dds_entity_t participant, std::size_t want) {
  std::set<std::string> seen;
  const dds_entity_t pubs = dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  for (int i = 0; i < 50 && seen.size() < want; ++i) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_read(pubs, samples, infos, 16, 16);
    for (dds_return_t k = 0; k < n; ++k) {
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[k]);
      void* ud = nullptr;
      size_t sz = 0;
      if (infos[k].valid_data && dds_qget_userdata(ep->qos, &ud, &sz) && ud != nullptr) {
        seen.insert(std::string(ep->topic_name) + " " + std::string(static_cast<const char*>(ud), sz));
        dds_free(ud);
      }
    }
    if (n > 0) dds_return_loan(pubs, samples, n);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  dds_delete(pubs);
  return seen;
}

void take_diag(dds_entity_t reader, std::vector<DiagSeen>& out) {
  take_all<diagnostic_msgs_msg_dds__DiagnosticArray_>(reader, [&](const diagnostic_msgs_msg_dds__DiagnosticArray_& a) {
    for (std::uint32_t k = 0; k < a.status._length; ++k) {
      const auto& s = a.status._buffer[k];
      DiagSeen d;
      d.level = s.level;
      d.name = s.name;
      d.hardware_id = s.hardware_id;
      d.message = s.message;
      for (std::uint32_t j = 0; j < s.values._length; ++j) {
        d.keys.insert(s.values._buffer[j].key);
        d.values[s.values._buffer[j].key] = s.values._buffer[j].value;
      }
      out.push_back(d);
    }
  });
}

// A fake systemd notification socket (AF_UNIX datagrams): everything the daemon sends, in order.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    ::unlink(path.c_str());
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~NotifySocket() {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  [[nodiscard]] bool bound() const { return bound_; }
  void drain(std::vector<std::string>& out) const {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

bool has_message(const std::vector<std::string>& notes, const std::string& needle) {
  return std::any_of(notes.begin(), notes.end(),
                     [&](const std::string& n) { return n.find(needle) != std::string::npos; });
}

// Writes cal as a calibration file (both triads in SI units).
bool write_calibration(const std::string& path, const corrector::ImuCalibration& cal, const std::string& date) {
  calib_file::CalibrationFile file;
  file.acc = calib_file::TriadCalibration{};
  file.acc->model = cal.acc;
  file.gyr = calib_file::TriadCalibration{};
  file.gyr->model = cal.gyr;
  file.gyr->raw_unit = calib_file::RawUnit::kRadPerSecond;
  file.gyr->output_unit = calib_file::OutputUnit::kRadPerSecond;
  file.method = "six-face";
  file.date = date;
  return calib_file::save_calibration(path, file).has_value();
}

// The rows of `imurt echo`'s CSV output (the header line skipped): samples and their sequence numbers.
void parse_echo(const std::string& out, const std::string& ns, std::vector<Received>& rows,
                std::vector<unsigned>& seqs) {
  std::size_t pos = out.find('\n');
  while (pos != std::string::npos && pos + 1 < out.size()) {
    const std::size_t end = out.find('\n', pos + 1);
    if (end == std::string::npos) break;  // a partial last line
    const std::string line = out.substr(pos + 1, end - pos - 1);
    pos = end;
    Received r;
    long long stamp = 0;
    unsigned seq = 0;
    char name[32] = {};
    ASSERT_EQ(std::sscanf(line.c_str(), "%lld,%31[^,],%u,%lf,%lf,%lf,%lf,%lf,%lf", &stamp, name, &seq, &r.gyr[0],
                          &r.gyr[1], &r.gyr[2], &r.acc[0], &r.acc[1], &r.acc[2]),
              9)
        << line;
    ASSERT_EQ(ns, name);
    r.stamp = stamp;
    rows.push_back(r);
    seqs.push_back(seq);
  }
}

template <class S>
void expect_counter_keys(const std::set<std::string>& keys, const std::string& prefix) {
  for_each_counter(S{}, [&](const CounterInfo& c, std::uint64_t) {
    EXPECT_EQ(keys.count(prefix + std::string(c.name)), 1u) << "diagnostics lack counter " << prefix << c.name;
  });
}

}  // namespace

TEST(HilDaemonDds, EverySampleOnceInOrderWithStampsCovariancesDiagnosticsAndNotify) {
  const std::string dir = test::temp_path("hil_daemon_dds", "");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", cal_path = dir + "/cal.yaml";
  const std::string cfg_path = dir + "/imurtd.yaml";
  const std::uint32_t domain = test::use_test_domain();
  NotifySocket notify(dir + "/notify.sock");
  ASSERT_TRUE(notify.bound());
  ::setenv("NOTIFY_SOCKET", (dir + "/notify.sock").c_str(), 1);
  ::setenv("WATCHDOG_USEC", "5000000", 1);

  const corrector::ImuCalibration cal = test::full_calibration();
  ASSERT_TRUE(write_calibration(cal_path, cal, "2026-12-01T00:00:00Z"));
  const int rate = 100;
  test::write_text(cfg_path, "imus:\n" +
                                 test::imu_entry(link, "test_imu",
                                                 "    rate: " + std::to_string(rate) +
                                                     "\n    calibration: " + cal_path + "\n    frame_id: test_link\n") +
                                 "socket: " + dir + "/imurt.sock\n");

  Subscriber sub(domain);
  ASSERT_TRUE(sub.ok());
  const dds_entity_t reliable = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/test_imu/data_raw", true);
  const dds_entity_t best_effort = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/test_imu/data_raw", false);
  const dds_entity_t diag = sub.reader(&diagnostic_msgs_msg_dds__DiagnosticArray__desc, "rt/diagnostics", true);
  ASSERT_GT(reliable, 0);
  ASSERT_GT(best_effort, 0);
  ASSERT_GT(diag, 0);

  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--profile", "static", "--seed", "31", "--rate", std::to_string(rate),
                         "--duration", "0", "--truth", truth}))
      << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("network loopback", true, 60000), std::string::npos) << daemon.err();

  std::vector<Received> rx, rx_be;
  std::vector<DiagSeen> diags;
  std::vector<std::string> notes;
  std::vector<std::int64_t> lag;  // receive time - stamp, ns
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (rx.size() < 400 && std::chrono::steady_clock::now() < deadline && daemon.running()) {
    const std::size_t before = rx.size();
    take_imu(reliable, rx);
    const std::int64_t now = realtime_ns();
    for (std::size_t i = before; i < rx.size(); ++i) lag.push_back(now - rx[i].stamp);
    take_imu(best_effort, rx_be);
    take_diag(diag, diags);
    notify.drain(notes);
    daemon.pump(10);
  }
  ASSERT_GE(rx.size(), 400u) << daemon.err();
  // Diagnostics come at 1 Hz: wait for one with the counters (the first may come before the device is streaming).
  while (std::chrono::steady_clock::now() < deadline &&
         std::none_of(diags.begin(), diags.end(), [](const DiagSeen& d) { return d.keys.count("samples") > 0; })) {
    take_imu(reliable, rx);
    take_imu(best_effort, rx_be);
    take_diag(diag, diags);
    daemon.pump(50);
  }
  // Writer USER_DATA: the ROS 2 type hashes the Jazzy rmws parse (the daemon's publications as discovered here,
  // while it runs).
  // want 3: polls the whole second for a writer beyond data_raw's and diagnostics' (there must be none)
  const std::set<std::string> user_data = discovered_writers(sub.participant(), 3);
  // The default outputs: data_raw and diagnostics only; no writer of data, mag or temperature exists.
  const bool no_aux_writer = std::none_of(user_data.begin(), user_data.end(), [](const std::string& w) {
    return w.rfind("rt/test_imu/data ", 0) == 0 || w.rfind("rt/test_imu/mag ", 0) == 0 ||
           w.rfind("rt/test_imu/temperature ", 0) == 0;
  });
  const bool imu_hash = user_data.count("rt/test_imu/data_raw " + ros2::type_hash_user_data(ros2::kImuTypeHash)) == 1;
  const bool diag_hash =
      user_data.count("rt/diagnostics " + ros2::type_hash_user_data(ros2::kDiagnosticArrayTypeHash)) == 1;

  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  // The publications written before the daemon ended.
  for (int i = 0; i < 20; ++i) {
    take_imu(reliable, rx);
    take_imu(best_effort, rx_be);
    take_diag(diag, diags);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  notify.drain(notes);
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");

  // Every sample once, in order: a contiguous run of the simulator's frames, the calibration applied.
  const std::vector<test::WireTruthRow> frames = intact_frames(truth);
  ASSERT_GT(frames.size(), rx.size());
  const std::vector<long> idx = match_in_order(rx, frames, cal);
  ASSERT_NE(idx.front(), -1) << "the first sample is no calibrated simulator frame";
  std::size_t unmatched = 0, skipped = 0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0) ++unmatched;
    if (i > 0 && idx[i] >= 0 && idx[i - 1] >= 0 && idx[i] != idx[i - 1] + 1) ++skipped;
  }
  EXPECT_EQ(unmatched, 0u);
  EXPECT_EQ(skipped, 0u) << "a reliable reader must get every sample once, in order";

  // Stamps: strictly increasing, on CLOCK_REALTIME (received within 5 s of the stamp), one frame id, covariances.
  const double gv = test::kGyroN * test::kGyroN * rate, av = test::kAccelN * test::kAccelN * rate;
  for (std::size_t i = 0; i < rx.size(); ++i) {
    if (i > 0) {
      ASSERT_GT(rx[i].stamp, rx[i - 1].stamp) << i;
    }
    ASSERT_EQ(rx[i].frame_id, "test_link");
    ASSERT_EQ(rx[i].ori_cov0, -1.0);
    for (int k = 0; k < 9; ++k) {
      const bool diagonal = k % 4 == 0;
      ASSERT_NEAR(rx[i].gyr_cov[k], diagonal ? gv : 0.0, 1e-12 * gv) << k;
      ASSERT_NEAR(rx[i].acc_cov[k], diagonal ? av : 0.0, 1e-12 * av) << k;
    }
  }
  ASSERT_FALSE(lag.empty());
  for (const std::int64_t l : lag) {
    EXPECT_GT(l, -100'000'000);  // a stamp is never in the future (beyond the clocks' read jitter)
    EXPECT_LT(l, 5'000'000'000);
  }

  // Best effort: served by the reliable writer, an ordered subsequence of the same frames.
  ASSERT_GT(rx_be.size(), 100u);
  const std::vector<long> idx_be = match_in_order(rx_be, frames, cal);
  EXPECT_EQ(std::count(idx_be.begin(), idx_be.end(), -1L), 0);
  for (std::size_t i = 1; i < rx_be.size(); ++i) ASSERT_GT(rx_be[i].stamp, rx_be[i - 1].stamp);

  // Diagnostics: this IMU's status with its hardware id and every declared counter, OK once streaming.
  auto streaming = std::find_if(diags.begin(), diags.end(), [](const DiagSeen& d) { return d.keys.count("samples"); });
  ASSERT_NE(streaming, diags.end());
  EXPECT_EQ(streaming->hardware_id, "LPMS-IG1-SIM SIM0000001");
  expect_counter_keys<session::SessionCounters>(streaming->keys, "");
  expect_counter_keys<pipeline::PipelineCounters>(streaming->keys, "");
  expect_counter_keys<rt::RtLoopCounters>(streaming->keys, "rt_");
  expect_counter_keys<daemon::PublisherCounters>(streaming->keys, "");
  expect_counter_keys<pipeline::OnlineAllanCounters>(streaming->keys, "allan_");
  EXPECT_TRUE(streaming->keys.count("allan_gyro_x_N"));
  EXPECT_TRUE(streaming->keys.count("calibration_file"));
  EXPECT_TRUE(std::any_of(diags.begin(), diags.end(), [](const DiagSeen& d) { return d.level == 0; }))
      << "no OK status while streaming";

  EXPECT_TRUE(imu_hash) << "rt/test_imu/data_raw USER_DATA";
  EXPECT_TRUE(no_aux_writer) << "default outputs: no data, mag or temperature writer";
  EXPECT_EQ(user_data.size(), 2u);
  EXPECT_TRUE(diag_hash) << "rt/diagnostics USER_DATA";

  // systemd notifications.
  EXPECT_TRUE(has_message(notes, "READY=1"));
  EXPECT_TRUE(has_message(notes, "WATCHDOG=1"));
  EXPECT_TRUE(has_message(notes, "STATUS=test_imu OK"));
  EXPECT_TRUE(has_message(notes, "STOPPING=1"));
  std::filesystem::remove_all(dir);
}

// outputs [quaternion, mag, temperature] with the simulator streaming them (its transmit mask as the daemon sets
// it, read back): rt/<ns>/data, /mag, /temperature exist with their type hashes; each carries every sample once and
// in order, with data_raw's stamp for the same sample, the same frame id, and the simulator's values as the wire
// carried them (data: the unit quaternion and the corrected acc/gyro of the same frame; mag in tesla; degC).
TEST(HilDaemonDds, DataMagTemperatureCarryTheSensorsOutputsWithDataRawsStamps) {
  const std::string dir = test::temp_path("hil_daemon_aux", "");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", cal_path = dir + "/cal.yaml";
  const std::string cfg_path = dir + "/imurtd.yaml";
  const std::uint32_t domain = test::use_test_domain();
  const corrector::ImuCalibration cal = test::full_calibration();
  ASSERT_TRUE(write_calibration(cal_path, cal, "2026-12-01T00:00:00Z"));
  const int rate = 100;
  test::write_text(cfg_path,
                   "imus:\n" +
                       test::imu_entry(link, "aux_imu",
                                       "    rate: " + std::to_string(rate) + "\n    calibration: " + cal_path +
                                           "\n    frame_id: aux_link\n"
                                           "    outputs: [quaternion, mag, temperature]\n") +
                       "socket: \"\"\n");
  Subscriber sub(domain);
  ASSERT_TRUE(sub.ok());
  const dds_entity_t raw = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/aux_imu/data_raw", true);
  const dds_entity_t data = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/aux_imu/data", true);
  const dds_entity_t mag = sub.reader(&sensor_msgs_msg_dds__MagneticField__desc, "rt/aux_imu/mag", true);
  const dds_entity_t temp = sub.reader(&sensor_msgs_msg_dds__Temperature__desc, "rt/aux_imu/temperature", true);
  ASSERT_GT(raw, 0);
  ASSERT_GT(data, 0);
  ASSERT_GT(mag, 0);
  ASSERT_GT(temp, 0);

  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--profile", "turntable", "--seed", "35", "--rate", std::to_string(rate),
                         "--duration", "0", "--truth", truth}))
      << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("network loopback", true, 60000), std::string::npos) << daemon.err();

  std::vector<Received> rx, rx_data;
  std::vector<ReceivedAux> rx_mag, rx_temp;
  auto take = [&] {
    take_imu(raw, rx);
    take_imu(data, rx_data);
    take_mag(mag, rx_mag);
    take_temperature(temp, rx_temp);
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while ((rx.size() < 400 || rx_data.size() < 300 || rx_mag.size() < 300 || rx_temp.size() < 300) &&
         std::chrono::steady_clock::now() < deadline && daemon.running()) {
    take();
    daemon.pump(10);
  }
  const std::set<std::string> writers = discovered_writers(sub.participant(), 5);
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  for (int i = 0; i < 20; ++i) {
    take();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  ASSERT_GE(rx.size(), 400u) << daemon.err();
  ASSERT_GE(rx_data.size(), 300u) << daemon.err();
  ASSERT_GE(rx_mag.size(), 300u) << daemon.err();
  ASSERT_GE(rx_temp.size(), 300u) << daemon.err();

  EXPECT_EQ(writers.count("rt/aux_imu/data " + ros2::type_hash_user_data(ros2::kImuTypeHash)), 1u);
  EXPECT_EQ(writers.count("rt/aux_imu/mag " + ros2::type_hash_user_data(ros2::kMagneticFieldTypeHash)), 1u);
  EXPECT_EQ(writers.count("rt/aux_imu/temperature " + ros2::type_hash_user_data(ros2::kTemperatureTypeHash)), 1u);

  // data_raw: a contiguous run of the simulator's frames (as in the first test); its stamps index the others.
  const std::vector<test::WireTruthRow> frames = intact_frames(truth);
  const std::vector<long> idx = match_in_order(rx, frames, cal);
  ASSERT_EQ(std::count(idx.begin(), idx.end(), -1L), 0);
  for (std::size_t i = 1; i < idx.size(); ++i) ASSERT_EQ(idx[i], idx[i - 1] + 1) << i;
  std::map<std::int64_t, long> frame_at_stamp;
  for (std::size_t i = 0; i < rx.size(); ++i) frame_at_stamp[rx[i].stamp] = idx[i];
  ASSERT_EQ(frame_at_stamp.size(), rx.size()) << "data_raw stamps are unique";

  // Each topic: every message's stamp is a data_raw stamp, the frames they name run on without a gap (every sample
  // once, in order), and the values are the frame's. The readers matched at slightly different times, so each run
  // may start a few samples apart; it must start within the first second.
  auto frames_of = [&](const auto& msgs, const char* topic) {
    std::vector<long> k;
    for (const auto& m : msgs) {
      const auto it = frame_at_stamp.find(m.stamp);
      EXPECT_NE(it, frame_at_stamp.end()) << topic << ": a stamp that data_raw never had: " << m.stamp;
      if (it == frame_at_stamp.end()) return std::vector<long>{};
      EXPECT_EQ(m.frame_id, "aux_link") << topic;
      k.push_back(it->second);
    }
    for (std::size_t i = 1; i < k.size(); ++i) EXPECT_EQ(k[i], k[i - 1] + 1) << topic << " message " << i;
    EXPECT_LE(k.front() - idx.front(), rate) << topic << " started late";
    return k;
  };
  const std::vector<long> kd = frames_of(rx_data, "data");
  const std::vector<long> km = frames_of(rx_mag, "mag");
  const std::vector<long> kt = frames_of(rx_temp, "temperature");
  ASSERT_EQ(kd.size(), rx_data.size());
  ASSERT_EQ(km.size(), rx_mag.size());
  ASSERT_EQ(kt.size(), rx_temp.size());
  const double rp = std::pow(1.0 * kDegToRad, 2), yaw = std::pow(2.0 * kDegToRad, 2);
  for (std::size_t i = 0; i < rx_data.size(); ++i) {
    const Received& r = rx_data[i];
    const test::WireTruthRow& t = frames[static_cast<std::size_t>(kd[i])];
    ASSERT_EQ(t.aux & 0xFu, 0xFu) << "the simulator streamed quaternion, calibrated mag and temperature";
    ASSERT_TRUE(matches(r, cal, t)) << "data carries the corrected acc/gyro of its own frame, message " << i;
    const double n = std::sqrt(double(t.quat[0]) * t.quat[0] + double(t.quat[1]) * t.quat[1] +
                               double(t.quat[2]) * t.quat[2] + double(t.quat[3]) * t.quat[3]);
    ASSERT_NEAR(r.ori[3], t.quat[0] / n, 1e-7) << i;  // w
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(r.ori[c], t.quat[c + 1] / n, 1e-7) << i;
    ASSERT_NEAR(r.ori_cov[0], rp, 1e-15);
    ASSERT_NEAR(r.ori_cov[4], rp, 1e-15);
    ASSERT_NEAR(r.ori_cov[8], yaw, 1e-15);
  }
  for (std::size_t i = 0; i < rx_mag.size(); ++i) {
    const test::WireTruthRow& t = frames[static_cast<std::size_t>(km[i])];
    for (int c = 0; c < 3; ++c) ASSERT_EQ(static_cast<float>(rx_mag[i].v[c]), t.mag[c]) << i;  // T, as on the wire
    for (double v : rx_mag[i].cov) ASSERT_EQ(v, 0.0) << "unknown covariance: all zero (MagneticField.msg)";
    const double b =
        std::sqrt(rx_mag[i].v[0] * rx_mag[i].v[0] + rx_mag[i].v[1] * rx_mag[i].v[1] + rx_mag[i].v[2] * rx_mag[i].v[2]);
    ASSERT_GT(b, 20e-6) << "the simulator's ~49 uT field, in tesla";
    ASSERT_LT(b, 100e-6);
  }
  for (std::size_t i = 0; i < rx_temp.size(); ++i) {
    const test::WireTruthRow& t = frames[static_cast<std::size_t>(kt[i])];
    ASSERT_EQ(static_cast<float>(rx_temp[i].v[0]), t.temp_c) << i;
    ASSERT_EQ(rx_temp[i].cov[0], 0.0) << "variance unknown (Temperature.msg)";
  }
  std::filesystem::remove_all(dir);
}

// The local socket: `imurt echo` prints the published samples as CSV (the simulator's frames, in order), `imurt
// monitor` one view per diagnostics round.
TEST(HilDaemonDds, LocalSocketClientsEchoAndMonitor) {
  const std::string dir = test::temp_path("hil_daemon_socket", "");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", sock = dir + "/imurt.sock";
  (void)test::use_test_domain();
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(
      {"--link", link, "--profile", "static", "--seed", "32", "--rate", "100", "--duration", "0", "--truth", truth}))
      << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--port", link, "--rt-priority", "0", "--namespace", "sock_imu", "--socket", sock},
                           test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("local socket " + sock, true, 60000), std::string::npos) << daemon.err();
  ASSERT_NE(daemon.wait_for_text("SIM0000001", true, 60000), std::string::npos) << daemon.err();

  test::Process echo;
  ASSERT_TRUE(echo.start({IMURT_CLI, "echo", "--socket", sock, "--count", "200"}, test::Stderr::kPipe));
  EXPECT_EQ(echo.wait(60000), 0) << echo.err();
  test::Process monitor;
  ASSERT_TRUE(monitor.start({IMURT_CLI, "monitor", "--socket", sock, "--rounds", "1"}, test::Stderr::kPipe));
  EXPECT_EQ(monitor.wait(60000), 0) << monitor.err();
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);

  ASSERT_EQ(echo.out().rfind("#stamp [ns],namespace,seq,", 0), 0u) << echo.out().substr(0, 200);
  std::vector<Received> rows;
  std::vector<unsigned> seqs;
  parse_echo(echo.out(), "sock_imu", rows, seqs);
  ASSERT_EQ(rows.size(), 200u);
  const std::vector<test::WireTruthRow> frames = intact_frames(truth);
  const std::vector<long> idx = match_in_order(rows, frames, corrector::ImuCalibration{});
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_GE(idx[i], 0) << i;
    ASSERT_EQ(idx[i], idx[i - 1] + 1) << i;
    ASSERT_EQ(seqs[i], seqs[i - 1] + 1) << i;
    ASSERT_GT(rows[i].stamp, rows[i - 1].stamp) << i;
  }
  EXPECT_NE(monitor.out().find("sock_imu"), std::string::npos) << monitor.out();
  EXPECT_NE(monitor.out().find("rate "), std::string::npos) << monitor.out();
  EXPECT_NE(monitor.out().find("samples "), std::string::npos) << monitor.out();
  std::filesystem::remove_all(dir);
}

// SIGHUP while a client reads: the calibration changes from one sample to the next, and no sample is lost (the
// sequence numbers and the simulator's frames run on without a gap across the reload).
TEST(HilDaemonDds, SighupReloadsTheCalibrationWithoutLosingASample) {
  const std::string dir = test::temp_path("hil_daemon_sighup", "");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", sock = dir + "/imurt.sock",
                    cal = dir + "/cal.yaml";
  (void)test::use_test_domain();
  corrector::ImuCalibration c1;
  c1.acc.b << 0.1, -0.2, 0.3;
  c1.gyr.b << 0.001, -0.002, 0.003;
  const corrector::ImuCalibration c2 = test::full_calibration();
  ASSERT_TRUE(write_calibration(cal, c1, "2026-12-01T00:00:00Z"));
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(
      {"--link", link, "--profile", "static", "--seed", "33", "--rate", "100", "--duration", "0", "--truth", truth}))
      << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start(
      {IMURTD, "--port", link, "--rt-priority", "0", "--namespace", "hup_imu", "--calib", cal, "--socket", sock},
      test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("SIM0000001", true, 60000), std::string::npos) << daemon.err();
  test::Process echo;
  ASSERT_TRUE(echo.start({IMURT_CLI, "echo", "--socket", sock}, test::Stderr::kPipe));
  auto pump_until_rows = [&](std::size_t lines) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end && echo.running() &&
           static_cast<std::size_t>(std::count(echo.out().begin(), echo.out().end(), '\n')) < lines) {
      echo.pump(20);
      daemon.pump(5);
    }
  };
  pump_until_rows(150);
  ASSERT_TRUE(write_calibration(cal, c2, "2026-12-02T00:00:00Z"));
  ASSERT_TRUE(daemon.signal(SIGHUP));
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end && daemon.err().find("calibration reloaded") == std::string::npos) {
    daemon.pump(20);
    echo.pump(5);
  }
  ASSERT_NE(daemon.err().find("calibration reloaded"), std::string::npos) << daemon.err();
  pump_until_rows(static_cast<std::size_t>(std::count(echo.out().begin(), echo.out().end(), '\n')) + 150);
  EXPECT_EQ(echo.stop(SIGTERM, 60000), 0) << echo.err();
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);

  std::vector<Received> rows;
  std::vector<unsigned> seqs;
  parse_echo(echo.out(), "hup_imu", rows, seqs);
  ASSERT_GT(rows.size(), 250u);
  const std::vector<test::WireTruthRow> frames = intact_frames(truth);
  // Each row: c1 or c2 applied to the frame after the previous row's.
  std::size_t k = 0, c1_rows = 0, c2_rows = 0, back_to_c1 = 0;
  for (; k < frames.size() && !matches(rows[0], c1, frames[k]); ++k) {
  }
  ASSERT_LT(k, frames.size()) << "the first row is no c1-calibrated simulator frame";
  for (std::size_t i = 0; i < rows.size(); ++i, ++k) {
    ASSERT_LT(k, frames.size());
    if (i > 0) {
      ASSERT_EQ(seqs[i], seqs[i - 1] + 1) << "a sample lost at row " << i;
    }
    const bool is1 = matches(rows[i], c1, frames[k]), is2 = matches(rows[i], c2, frames[k]);
    ASSERT_TRUE(is1 || is2) << "row " << i << " is neither calibration applied to the next frame";
    if (is1 && c2_rows > 0) ++back_to_c1;
    ++(is2 ? c2_rows : c1_rows);
  }
  EXPECT_GT(c1_rows, 100u);
  EXPECT_GT(c2_rows, 100u);
  EXPECT_EQ(back_to_c1, 0u);
  std::filesystem::remove_all(dir);
}

// SIGHUP with a configuration file (imurtd --config): a new calibration file, new noise densities and a new frame id
// take effect from one sample to the next, nothing lost; a changed rate is named as needing a restart (the stream
// stays at the running rate) and shows in the diagnostics' restart_pending; a configuration that no longer
// validates changes nothing and is named with its line and key.
TEST(HilDaemonDds, SighupAppliesCalibrationNoiseAndFrameIdFromTheConfigAndNamesWhatNeedsARestart) {
  const std::string dir = test::temp_path("hil_daemon_hupcfg", "");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", cal = dir + "/cal.yaml",
                    cfg_path = dir + "/imurtd.yaml";
  const std::uint32_t domain = test::use_test_domain();
  const corrector::ImuCalibration c2 = test::full_calibration();
  ASSERT_TRUE(write_calibration(cal, c2, "2026-12-02T00:00:00Z"));
  const std::string entry = "  - port: " + link + "\n    namespace: hupcfg\n    rt_priority: 0\n";
  test::write_text(cfg_path, "imus:\n" + entry +
                                 "    noise: {gyro: [2.0e-4, 2.0e-4, 2.0e-4], accel: [1.5e-3, 1.5e-3, 1.5e-3]}\n"
                                 "socket: \"\"\n");
  Subscriber sub(domain);
  ASSERT_TRUE(sub.ok());
  const dds_entity_t reader = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/hupcfg/data_raw", true);
  const dds_entity_t diag = sub.reader(&diagnostic_msgs_msg_dds__DiagnosticArray__desc, "rt/diagnostics", true);
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(
      {"--link", link, "--profile", "static", "--seed", "35", "--rate", "100", "--duration", "0", "--truth", truth}))
      << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));
  std::vector<Received> rx;
  std::vector<DiagSeen> diags;
  auto pump_until = [&](const std::function<bool()>& done) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end && daemon.running() && !done()) {
      daemon.pump(20);
      take_imu(reader, rx);
      take_diag(diag, diags);
    }
    return done();
  };
  ASSERT_TRUE(pump_until([&] { return rx.size() >= 150; })) << daemon.err();
  // Calibration file added, noise x2 (variance x4), frame id renamed, rate 100 -> 200 (needs a restart).
  test::write_text(cfg_path, "imus:\n" + entry + "    calibration: " + cal +
                                 "\n    frame_id: imu_link_2\n    rate: 200\n"
                                 "    noise: {gyro: [4.0e-4, 4.0e-4, 4.0e-4], accel: [3.0e-3, 3.0e-3, 3.0e-3]}\n"
                                 "socket: \"\"\n");
  ASSERT_TRUE(daemon.signal(SIGHUP));
  ASSERT_TRUE(pump_until([&] { return daemon.err().find("needs a restart") != std::string::npos; })) << daemon.err();
  const std::size_t after_first = rx.size();
  ASSERT_TRUE(pump_until([&] { return rx.size() >= after_first + 150; })) << daemon.err();
  // A configuration that does not validate: nothing changes.
  test::write_text(cfg_path, "imus:\n" + entry + "    rate: 0\nsocket: \"\"\n");
  ASSERT_TRUE(daemon.signal(SIGHUP));
  ASSERT_TRUE(pump_until([&] { return daemon.err().find("SIGHUP: error") != std::string::npos; })) << daemon.err();
  const std::size_t after_second = rx.size();
  ASSERT_TRUE(pump_until([&] {
    if (rx.size() < after_second + 150) return false;
    return std::any_of(diags.begin(), diags.end(), [](const DiagSeen& d) {
      return d.values.count("config_reloads_rejected") != 0 && d.values.at("config_reloads_rejected") == "1";
    });
  })) << daemon.err();
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);

  const std::string& err = daemon.err();
  EXPECT_NE(err.find("frame_id imu_link -> imu_link_2"), std::string::npos) << err;
  EXPECT_NE(err.find("rate changed: needs a restart"), std::string::npos) << err;
  const std::size_t bad = err.find("SIGHUP: error");
  ASSERT_NE(bad, std::string::npos) << err;
  const std::string bad_line = err.substr(bad, err.find('\n', bad) - bad);
  EXPECT_NE(bad_line.find(cfg_path + ":"), std::string::npos) << bad_line;  // file:line:column
  EXPECT_NE(bad_line.find("rate"), std::string::npos) << bad_line;
  EXPECT_NE(bad_line.find("nothing applied"), std::string::npos) << bad_line;

  // Every sample once: identity-corrected frames, then c2-corrected ones, the next frame each time.
  const std::vector<test::WireTruthRow> frames = intact_frames(truth);
  const corrector::ImuCalibration c1{};
  std::size_t k = 0;
  for (; k < frames.size() && !matches(rx[0], c1, frames[k]); ++k) {
  }
  ASSERT_LT(k, frames.size()) << "the first sample is no simulator frame";
  const double v1g = 2.0e-4 * 2.0e-4 * 100, v2g = 4.0e-4 * 4.0e-4 * 100;  // N^2 x rate, the rate still 100 Hz
  const double v1a = 1.5e-3 * 1.5e-3 * 100, v2a = 3.0e-3 * 3.0e-3 * 100;
  int phase_cal = 1, phase_frame = 1, phase_noise = 1;
  for (std::size_t i = 0; i < rx.size(); ++i, ++k) {
    ASSERT_LT(k, frames.size());
    const Received& r = rx[i];
    const bool is1 = matches(r, c1, frames[k]), is2 = matches(r, c2, frames[k]);
    ASSERT_TRUE(is1 || is2) << "sample " << i << " is not the next frame: one was lost or repeated";
    if (is2) phase_cal = 2;
    EXPECT_FALSE(is1 && !is2 && phase_cal == 2) << "sample " << i << " went back to the old calibration";
    if (r.frame_id == "imu_link_2") phase_frame = 2;
    EXPECT_EQ(r.frame_id, phase_frame == 1 ? "imu_link" : "imu_link_2") << i;
    if (test::near(r.gyr_cov[0], v2g)) phase_noise = 2;
    EXPECT_TRUE(test::near(r.gyr_cov[0], phase_noise == 1 ? v1g : v2g)) << i << " " << r.gyr_cov[0];
    EXPECT_TRUE(test::near(r.acc_cov[8], phase_noise == 1 ? v1a : v2a)) << i << " " << r.acc_cov[8];
    if (i > 0) {
      const double dt = static_cast<double>(r.stamp - rx[i - 1].stamp) * 1e-9;
      EXPECT_GT(dt, 0.0075) << "sample " << i << ": the rate changed without a restart";
    }
  }
  EXPECT_EQ(phase_cal, 2);
  EXPECT_EQ(phase_frame, 2);
  EXPECT_EQ(phase_noise, 2);
  const DiagSeen* last = nullptr;
  for (const DiagSeen& d : diags)
    if (d.values.count("restart_pending") != 0) last = &d;
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->values.at("restart_pending"), "rate");
  EXPECT_EQ(last->values.at("config_reloads_ok"), "1");
  EXPECT_EQ(last->values.at("config_reloads_rejected"), "1");
  EXPECT_NE(last->values.at("calibration_file").find(cal), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Two IMUs in one daemon; the second is unplugged for 3 s and comes back: its status goes from OK to ERROR or STALE
// and back to OK, its stamps keep increasing across the reconnect, and the first IMU streams on, OK, throughout.
// The first runs the default one-thread pipeline, the second `threads: 2` (corrector on its own RT thread).
TEST(HilDaemonDds, TwoImusOneUnpluggedTheOtherStreamsOn) {
  const std::string dir = test::temp_path("hil_daemon_two", "");
  const std::string link_a = dir + "/ig1a", link_b = dir + "/ig1b", cfg_path = dir + "/imurtd.yaml";
  const std::uint32_t domain = test::use_test_domain();
  test::write_text(cfg_path, "imus:\n" + test::imu_entry(link_a, "imu_a") +
                                 test::imu_entry(link_b, "imu_b", "    threads: 2\n") + "socket: \"\"\n");
  Subscriber sub(domain);
  ASSERT_TRUE(sub.ok());
  const dds_entity_t ra = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/imu_a/data_raw", true);
  const dds_entity_t rb = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/imu_b/data_raw", true);
  const dds_entity_t diag = sub.reader(&diagnostic_msgs_msg_dds__DiagnosticArray__desc, "rt/diagnostics", true);
  test::SimProcess sim_a, sim_b;
  ASSERT_TRUE(sim_a.start({"--link", link_a, "--seed", "34", "--rate", "100", "--duration", "0"}))
      << sim_a.first_line();
  ASSERT_TRUE(sim_b.start({"--link", link_b, "--seed", "35", "--rate", "100", "--duration", "0", "--disconnect-after",
                           "4", "--reappear-after", "3"}))
      << sim_b.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));

  std::vector<Received> a, b;
  std::vector<DiagSeen> diags;
  // B's phases from its statuses: 0 not yet OK, 1 OK, 2 not OK after OK (unplugged), 3 OK again.
  int phase = 0;
  std::size_t a_at_unplug = 0, a_at_back = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (phase < 3 && std::chrono::steady_clock::now() < deadline && daemon.running()) {
    take_imu(ra, a);
    take_imu(rb, b);
    const std::size_t before = diags.size();
    take_diag(diag, diags);
    for (std::size_t i = before; i < diags.size(); ++i) {
      if (diags[i].name.find("imu_b") == std::string::npos) continue;
      const bool ok = diags[i].level == 0;
      if ((phase == 0 && ok) || (phase == 2 && ok)) ++phase;
      if (phase == 1 && (diags[i].level == 2 || diags[i].level == 3)) {
        ++phase;
        a_at_unplug = a.size();
      }
      if (phase == 3) a_at_back = a.size();
    }
    daemon.pump(10);
    sim_b.pump(1);
  }
  ASSERT_EQ(phase, 3) << "imu_b: OK, then ERROR/STALE while unplugged, then OK again\n" << daemon.err();
  for (int i = 0; i < 100; ++i) {  // a little more of both after the reconnect
    take_imu(ra, a);
    take_imu(rb, b);
    daemon.pump(10);
  }
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim_a.stop(SIGTERM), 0);
  EXPECT_EQ(sim_b.stop(SIGTERM), 0);

  EXPECT_GT(a_at_back - a_at_unplug, 100u) << "imu_a must stream on while imu_b is unplugged";
  bool a_ok = false;
  for (const DiagSeen& d : diags) {
    if (d.name.find("imu_a") == std::string::npos) continue;
    if (a_ok) {
      EXPECT_EQ(d.level, 0) << d.message;
    }
    a_ok = a_ok || d.level == 0;
  }
  EXPECT_TRUE(a_ok);
  ASSERT_GT(b.size(), 200u);
  for (std::size_t i = 1; i < b.size(); ++i) ASSERT_GT(b[i].stamp, b[i - 1].stamp) << "imu_b stamp " << i;
  for (std::size_t i = 1; i < a.size(); ++i) ASSERT_GT(a[i].stamp, a[i - 1].stamp) << "imu_a stamp " << i;
  std::filesystem::remove_all(dir);
}

// A reliable subscriber that stops reading costs the real-time loop nothing: after seconds of it, no sample was
// dropped anywhere in the daemon (raw ring, output ring, DDS writes), and a second reader got every sample.
TEST(HilDaemonDds, ASubscriberThatStopsReadingCostsTheRtLoopNothing) {
  const std::string dir = test::temp_path("hil_daemon_stuck", "");
  const std::string link = dir + "/ig1", cfg_path = dir + "/imurtd.yaml";
  const std::uint32_t domain = test::use_test_domain();
  test::write_text(cfg_path, "imus:\n" + test::imu_entry(link, "stuck_imu", "    rate: 200\n") + "socket: \"\"\n");
  Subscriber sub(domain);
  ASSERT_TRUE(sub.ok());
  const dds_entity_t stuck = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/stuck_imu/data_raw", true, true);
  const dds_entity_t live = sub.reader(&sensor_msgs_msg_dds__Imu__desc, "rt/stuck_imu/data_raw", true);
  const dds_entity_t diag = sub.reader(&diagnostic_msgs_msg_dds__DiagnosticArray__desc, "rt/diagnostics", true);
  ASSERT_GT(stuck, 0);
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--seed", "36", "--rate", "200", "--duration", "0"})) << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));
  std::vector<Received> rx;
  std::vector<DiagSeen> diags;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  while (rx.size() < 1200 && std::chrono::steady_clock::now() < deadline && daemon.running()) {
    take_imu(live, rx);
    take_diag(diag, diags);
    daemon.pump(10);
  }
  ASSERT_GE(rx.size(), 1200u) << daemon.err();
  // The next status after this point covers the stuck reader's whole life.
  const std::size_t before = diags.size();
  while (std::chrono::steady_clock::now() < deadline && diags.size() == before) {
    take_imu(live, rx);
    take_diag(diag, diags);
    daemon.pump(10);
  }
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  ASSERT_GT(diags.size(), before);
  const DiagSeen& last = diags.back();
  ASSERT_TRUE(last.values.count("published")) << last.message;
  EXPECT_GT(std::stoull(last.values.at("published")), 1000u);
  for (const char* key : {"ring_overflows", "output_dropped", "publish_failed"})
    EXPECT_EQ(last.values.at(key), "0") << key;
  // The live reader: every sample, 5 ms apart (200 Hz), none missing.
  for (std::size_t i = 1; i < rx.size(); ++i) ASSERT_LT(rx[i].stamp - rx[i - 1].stamp, 7'500'000) << i;
  void* held[16] = {};
  dds_sample_info_t infos[16];
  const dds_return_t n = dds_read(stuck, held, infos, 16, 16);
  EXPECT_GT(n, 0) << "the stuck reader was matched and holds samples";
  if (n > 0) dds_return_loan(stuck, held, n);
  std::filesystem::remove_all(dir);
}

// Rolling raw capture: files rotate (here every second), only the newest max_files stay, and each one replays
// through `imurt replay` into the samples it holds.
TEST(HilDaemonDds, RollingCaptureRotatesKeepsTheNewestAndReplays) {
  const std::string dir = test::temp_path("hil_daemon_rec", "");
  const std::string link = dir + "/ig1", rec = dir + "/rec", cfg_path = dir + "/imurtd.yaml";
  std::filesystem::create_directories(rec);
  (void)test::use_test_domain();
  test::write_text(cfg_path,
                   "imus:\n" +
                       test::imu_entry(link, "rec/imu",
                                       "    recording: {directory: " + rec +
                                           ", max_file_bytes: 1000000, max_file_seconds: 1, max_files: 3}\n") +
                       "socket: \"\"\n");
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--seed", "38", "--rate", "100", "--duration", "0"})) << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURTD, "--config", cfg_path}, test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("SIM0000001", true, 60000), std::string::npos) << daemon.err();
  auto files = [&] {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(rec)) names.push_back(e.path().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  // Wait until the fifth file exists (four rotations: the first two are gone by then).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && daemon.running() &&
         (files().empty() || files().back().find("-000004.cap") == std::string::npos))
    daemon.pump(100);
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  const std::vector<std::string> kept = files();
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_NE(kept.front().find("/rec_imu-"), std::string::npos) << kept.front();
  EXPECT_NE(kept.front().find("-000002.cap"), std::string::npos) << kept.front();
  // A full middle file: about one second of samples at 100 Hz.
  test::Process replay;
  ASSERT_TRUE(replay.start({IMURT_CLI, "replay", kept[1]}, test::Stderr::kPipe));
  EXPECT_EQ(replay.wait(60000), 0) << replay.err();
  const auto rows = std::count(replay.out().begin(), replay.out().end(), '\n');
  EXPECT_GT(rows, 60) << replay.err();
  EXPECT_LT(rows, 160) << replay.err();
  std::filesystem::remove_all(dir);
}
