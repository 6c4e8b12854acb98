// The simulator as a separate process on a pty: GET commands and their replies, the stream against the truth file,
// clean exit on SIGTERM (symlink removed), disconnect and reappear behind the same symlink.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"
#include "sim_process.hpp"

using namespace imurt;
using lpbus::Command;

namespace {

std::string tmp_dir() {
  std::string d = std::string(IMURT_BINARY_DIR) + "/hil_sim_" + std::to_string(::getpid());
  ::mkdir(d.c_str(), 0755);
  return d;
}

int open_port(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return -1;
  termios t{};
  tcgetattr(fd, &t);
  cfmakeraw(&t);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF);
  tcsetattr(fd, TCSANOW, &t);
  tcflush(fd, TCIOFLUSH);
  return fd;
}

struct Rx {
  std::uint16_t command;
  std::vector<std::uint8_t> payload;
};

// Reads frames for up to timeout_ms, stopping early when stop(frame) is true. Returns false on EOF/EIO (hangup).
bool read_frames(int fd, lpbus::Parser& p, std::vector<Rx>& out, int timeout_ms,
                 const std::function<bool(const Rx&)>& stop = nullptr) {
  const auto t_end = monotonic_now() + static_cast<Nanoseconds>(timeout_ms) * 1'000'000;
  std::uint8_t buf[4096];
  bool done = false;
  while (!done && monotonic_now() < t_end) {
    pollfd pfd{fd, POLLIN, 0};
    const int pr = poll(&pfd, 1, 20);
    if (pr <= 0) continue;
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EAGAIN) continue;
    if (n <= 0) return false;
    p.feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), monotonic_now(),
           [&](const lpbus::Frame& f) {
             out.push_back({f.command, {f.payload.begin(), f.payload.end()}});
             if (stop && stop(out.back())) done = true;
           });
  }
  return true;
}

void send(int fd, Command c, std::optional<std::uint32_t> v = std::nullopt) {
  std::array<std::uint8_t, 32> b{};
  const std::size_t n = v ? lpbus::encode_command_u32(1, c, *v, b) : lpbus::encode_command(1, c, b);
  ASSERT_EQ(::write(fd, b.data(), n), static_cast<ssize_t>(n));
}

// Sends a command and returns its reply (data frames in between are skipped).
Rx transact(int fd, lpbus::Parser& p, Command c, std::optional<std::uint32_t> v = std::nullopt) {
  send(fd, c, v);
  std::vector<Rx> got;
  const std::uint16_t want_get = static_cast<std::uint16_t>(c);
  read_frames(fd, p, got, 2000,
              [&](const Rx& r) { return r.command <= 1 || (r.command == want_get && r.command != 9); });
  for (const auto& r : got)
    if (r.command <= 1 || (r.command == want_get && r.command != 9)) return r;
  return {0xFFFF, {}};
}

struct TruthRow {
  std::uint32_t ticks;
  float acc[3], gyr[3];
  int sent, intact;
};

std::vector<TruthRow> read_truth(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<TruthRow> rows;
  while (std::getline(in, line)) {
    TruthRow r{};
    unsigned long long f, pc;
    if (std::sscanf(line.c_str(), "%llu,%u,%g,%g,%g,%g,%g,%g,%d,%d,%llu", &f, &r.ticks, &r.acc[0], &r.acc[1], &r.acc[2],
                    &r.gyr[0], &r.gyr[1], &r.gyr[2], &r.sent, &r.intact, &pc) == 11)
      rows.push_back(r);
  }
  return rows;
}

bool is_symlink(const std::string& p) {
  struct stat st {};
  return lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

}  // namespace

TEST(HilSim, CommandsAndStreamOverPty) {
  const std::string dir = tmp_dir(), link = dir + "/ig1", truth = dir + "/truth.csv";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--rate", "100", "--duration", "0", "--truth", truth}))
      << "no 'pty:' line from " << IMURT_CLI;
  ASSERT_EQ(sim.first_line().rfind("pty: /dev/pts/", 0), 0u) << sim.first_line();
  ASSERT_TRUE(is_symlink(link));
  const int fd = open_port(link);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  lpbus::Parser p;

  EXPECT_EQ(transact(fd, p, Command::kGotoCommandMode).command, 0);
  const Rx model = transact(fd, p, Command::kGetSensorModel);
  EXPECT_EQ(model.command, 20);
  EXPECT_EQ(lpbus::decode_string24(model.payload), "LPMS-IG1-SIM");
  EXPECT_EQ(lpbus::decode_u32(transact(fd, p, Command::kGetStreamFreq).payload), 100u);
  EXPECT_EQ(transact(fd, p, Command::kSetStreamFreq, 250).command, 0);
  EXPECT_EQ(transact(fd, p, Command::kSetStreamFreq, 333).command, 1);
  EXPECT_EQ(lpbus::decode_u32(transact(fd, p, Command::kGetStreamFreq).payload), 250u);
  EXPECT_EQ(lpbus::decode_u32(transact(fd, p, Command::kGetImuTransmitData).payload), 0x1080Du);
  EXPECT_EQ(transact(fd, p, Command::kGotoStreamMode).command, 0);

  std::vector<Rx> got;
  ASSERT_TRUE(read_frames(fd, p, got, 1500));
  ::close(fd);
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  EXPECT_FALSE(is_symlink(link)) << "symlink left behind";

  lpbus::DataFormat fmt;
  fmt.mask = 0x1080D;
  std::vector<ImuSample> samples;
  for (const Rx& r : got) {
    if (r.command != 9) continue;
    lpbus::ImuData d;
    ASSERT_TRUE(lpbus::decode_data(r.payload, fmt, d));
    ImuSample s;
    lpbus::to_sample(d, fmt, lpbus::GyroSource::kAuto, s);
    samples.push_back(s);
  }
  ASSERT_GT(samples.size(), 250u);  // ~1.5 s at 250 Hz
  // Every sample arrives once, in order, with the values the simulator recorded.
  const auto rows = read_truth(truth);
  std::size_t j = 0;
  while (j < rows.size() && rows[j].ticks != samples.back().sensor_ticks) ++j;
  ASSERT_LT(j, rows.size());
  const std::size_t first = j + 1 - samples.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const TruthRow& r = rows[first + i];
    ASSERT_EQ(samples[i].sensor_ticks, r.ticks) << i;
    EXPECT_EQ(r.intact, 1);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(samples[i].acc[k], r.acc[k]);
      EXPECT_EQ(samples[i].gyr[k], r.gyr[k]);
    }
    if (i > 0) {
      EXPECT_EQ(samples[i].sensor_ticks - samples[i - 1].sensor_ticks, 2u);  // 250 Hz
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(HilSim, PacedInRealTime) {
  const std::string dir = tmp_dir(), link = dir + "/pace";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--rate", "200", "--duration", "0"}));
  const int fd = open_port(link);
  ASSERT_GE(fd, 0);
  lpbus::Parser p;
  std::vector<Rx> got;
  read_frames(fd, p, got, 300);  // settle
  got.clear();
  const auto t0 = monotonic_now();
  read_frames(fd, p, got, 2000);
  const double s = static_cast<double>(monotonic_now() - t0) * 1e-9;
  ::close(fd);
  EXPECT_EQ(sim.stop(SIGINT), 0);
  EXPECT_NEAR(static_cast<double>(got.size()) / s, 200.0, 10.0);
  std::filesystem::remove_all(dir);
}

TEST(HilSim, DisconnectAndReappearBehindTheSameLink) {
  const std::string dir = tmp_dir(), link = dir + "/usb", log = dir + "/faults.yaml";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--rate", "100", "--duration", "0", "--disconnect-after", "1.0",
                         "--reappear-after", "0.5", "--fault-log", log}));
  int fd = open_port(link);
  ASSERT_GE(fd, 0);
  lpbus::Parser p;
  std::vector<Rx> got;
  // Stream until the device goes away (read returns EOF/EIO on the old slave).
  EXPECT_FALSE(read_frames(fd, p, got, 3000)) << "no hangup seen";
  ::close(fd);
  EXPECT_GT(got.size(), 50u);
  // The link comes back, pointing at a fresh pty; the sensor powered up again (ticks restart at 0).
  const std::string second = sim.read_line(3000);
  EXPECT_EQ(second.rfind("pty: /dev/pts/", 0), 0u) << second;
  fd = -1;
  for (int i = 0; i < 100 && fd < 0; ++i) {
    fd = open_port(link);
    if (fd < 0) usleep(20000);
  }
  ASSERT_GE(fd, 0);
  lpbus::Parser p2;
  std::vector<Rx> again;
  read_frames(fd, p2, again, 400);
  ::close(fd);
  ASSERT_GT(again.size(), 10u);
  lpbus::DataFormat fmt;
  fmt.mask = 0x1080D;
  lpbus::ImuData d;
  ASSERT_TRUE(lpbus::decode_data(again[0].payload, fmt, d));
  EXPECT_LT(d.timestamp_ticks, 250u);  // < 0.5 s since power-up
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  std::ifstream in(log);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("disconnects: "), std::string::npos);
  EXPECT_EQ(text.find("disconnects: 0\n"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

TEST(HilSim, BadArgumentsFailWithAClearMessage) {
  test::SimProcess sim;
  // --out and --pty together: exits 1 with an error on stderr and no 'pty:' line.
  EXPECT_FALSE(sim.start({"--out", "/tmp/x"}));
  EXPECT_EQ(sim.stop(0), 1);
}

// `imurt sim --connect SOCKET`: the simulator as the client of a listening Unix socket (QEMU's usb-serial chardev in
// the VM tier): it answers commands and streams there; --disconnect-after closes the socket (the guest's adapter
// unplugs) and --reappear-after connects again (it is plugged back, powered up).
TEST(HilSim, ServesAListeningSocketAndReconnectsAfterAnUnplug) {
  const std::string dir = tmp_dir(), path = dir + "/usb.sock";
  ::unlink(path.c_str());
  const int srv = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(srv, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  ASSERT_EQ(::bind(srv, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0) << std::strerror(errno);
  ASSERT_EQ(::listen(srv, 2), 0);
  test::SimProcess sim;
  ASSERT_TRUE(sim.start_on_socket(
      path, {"--rate", "100", "--duration", "0", "--disconnect-after", "0.8", "--reappear-after", "0.3"}))
      << sim.first_line();
  EXPECT_EQ(sim.first_line(), "connected: " + path);
  const int c1 = ::accept4(srv, nullptr, nullptr, SOCK_CLOEXEC);
  ASSERT_GE(c1, 0);
  lpbus::Parser p;
  EXPECT_EQ(transact(c1, p, Command::kGotoCommandMode).command, 0);
  EXPECT_EQ(lpbus::decode_string24(transact(c1, p, Command::kGetSensorModel).payload), "LPMS-IG1-SIM");
  EXPECT_EQ(transact(c1, p, Command::kGotoStreamMode).command, 0);
  std::vector<Rx> got;
  EXPECT_FALSE(read_frames(c1, p, got, 3000)) << "the simulator should close the socket after 0.8 s";
  ::close(c1);
  EXPECT_GT(std::count_if(got.begin(), got.end(), [](const Rx& r) { return r.command == 9; }), 20);
  // Plugged back: a new connection; the device powered up streaming, as at the start.
  const int c2 = ::accept4(srv, nullptr, nullptr, SOCK_CLOEXEC);
  ASSERT_GE(c2, 0);
  EXPECT_EQ(sim.read_line(3000), "connected: " + path);
  std::vector<Rx> again;
  lpbus::Parser p2;
  (void)read_frames(c2, p2, again, 300);
  EXPECT_GT(std::count_if(again.begin(), again.end(), [](const Rx& r) { return r.command == 9; }), 5);
  ::close(c2);
  ::close(srv);
  EXPECT_EQ(sim.stop(SIGTERM), 0);
}

TEST(HilSim, OneLiveOrFileTransportAtATime) {
  const auto r = test::run_cli({"sim", "--pty", "--connect", "/tmp/x.sock", "--duration", "1"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("give exactly one of --pty, --connect SOCKET or --out FILE"), std::string::npos) << r.err;
}
