// Transports: termios on a pty pair made in-test, deadlines, hang-up, raw mode; libserialport errors; selection.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "imurt/transport/transport.hpp"

using namespace imurt;
using namespace imurt::transport;

namespace {

struct PtyPair {
  int master = -1, slave = -1;
  std::string path;
  PtyPair() {
    termios tio{};
    cfmakeraw(&tio);
    if (openpty(&master, &slave, nullptr, &tio, nullptr) != 0) std::abort();
    char name[128];
    if (ttyname_r(slave, name, sizeof name) != 0) std::abort();
    path = name;
  }
  ~PtyPair() {
    if (master >= 0) ::close(master);
    if (slave >= 0) ::close(slave);
  }
  void close_master() {
    ::close(master);
    master = -1;
  }
};

Nanoseconds ms(int n) {
  return Nanoseconds{n} * 1'000'000;
}

}  // namespace

TEST(TermiosTransport, ReadsWhatTheOtherEndWritesRawAndUntranslated) {
  PtyPair pty;
  TermiosTransport t(pty.path, 921600);
  const Status o = t.open();
  ASSERT_TRUE(o) << o.error().message;
  // XON/XOFF, CR/LF and 0x3A bytes must all arrive untouched (the real capture lost 0x11/0x13 to IXON).
  const std::uint8_t msg[] = {0x3A, 0x11, 0x13, 0x0D, 0x0A, 0x00, 0xFF, 0x03, 0x7F};
  ASSERT_EQ(::write(pty.master, msg, sizeof msg), static_cast<ssize_t>(sizeof msg));
  std::uint8_t buf[64];
  std::size_t got = 0;
  const Nanoseconds before = monotonic_now();
  while (got < sizeof msg) {
    const IoResult r = t.read(std::span<std::uint8_t>(buf + got, sizeof buf - got), monotonic_now() + ms(500));
    ASSERT_EQ(r.status, IoStatus::kOk);
    EXPECT_GE(r.host_time_ns, before);
    got += r.bytes;
  }
  EXPECT_EQ(std::memcmp(buf, msg, sizeof msg), 0);
  // and the other direction
  const IoResult w = t.write(std::span<const std::uint8_t>(msg, sizeof msg), monotonic_now() + ms(500));
  ASSERT_EQ(w.status, IoStatus::kOk);
  EXPECT_EQ(w.bytes, sizeof msg);
  std::uint8_t back[64];
  std::size_t n = 0;
  while (n < sizeof msg) {
    const ssize_t r = ::read(pty.master, back + n, sizeof back - n);
    ASSERT_GT(r, 0);
    n += static_cast<std::size_t>(r);
  }
  EXPECT_EQ(std::memcmp(back, msg, sizeof msg), 0);
  EXPECT_EQ(t.name(), pty.path);
}

TEST(TermiosTransport, ReadTimesOutAtTheDeadline) {
  PtyPair pty;
  TermiosTransport t(pty.path, 115200);
  ASSERT_TRUE(t.open());
  std::uint8_t buf[16];
  const Nanoseconds start = monotonic_now();
  const IoResult r = t.read(buf, start + ms(60));
  const Nanoseconds took = monotonic_now() - start;
  EXPECT_EQ(r.status, IoStatus::kTimeout);
  EXPECT_EQ(r.bytes, 0u);
  EXPECT_GE(took, ms(59));
  EXPECT_LT(took, ms(400));
  // a deadline in the past returns at once
  const Nanoseconds s2 = monotonic_now();
  EXPECT_EQ(t.read(buf, s2 - ms(5)).status, IoStatus::kTimeout);
  EXPECT_LT(monotonic_now() - s2, ms(50));
}

TEST(TermiosTransport, DetectsHangUpWhenTheOtherEndCloses) {
  PtyPair pty;
  TermiosTransport t(pty.path, 921600);
  ASSERT_TRUE(t.open());
  const std::uint8_t b[] = {1, 2, 3};
  ASSERT_EQ(::write(pty.master, b, 3), 3);
  ::close(pty.slave);  // only the transport holds the slave now
  pty.slave = -1;
  pty.close_master();
  std::uint8_t buf[16];
  IoResult r{};
  for (int i = 0; i < 5; ++i) {  // pending bytes may or may not survive the hang-up; then EOF
    r = t.read(buf, monotonic_now() + ms(500));
    if (r.status != IoStatus::kOk) break;
  }
  EXPECT_EQ(r.status, IoStatus::kEof) << to_string(r.status);
  const IoResult w = t.write(std::span<const std::uint8_t>(b, 3), monotonic_now() + ms(100));
  EXPECT_NE(w.status, IoStatus::kOk);
}

namespace {
// An open() of a path with nothing behind it: ENOENT, absent (worth retrying), and the message names the path.
void expect_missing_port(const Status& o, const std::string& path) {
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().code, ENOENT);
  EXPECT_TRUE(is_absent(o.error()));
  EXPECT_NE(o.error().message.find(path), std::string::npos) << o.error().message;
}
}  // namespace

TEST(TermiosTransport, OpenErrorsNameThePort) {
  TermiosTransport missing("/dev/imurt-no-such-port", 921600);
  expect_missing_port(missing.open(), "/dev/imurt-no-such-port");
  // a regular file is not a terminal
  const std::string file = ::testing::TempDir() + "imurt_not_a_tty";
  {
    FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
  }
  TermiosTransport not_tty(file, 921600);
  const Status o2 = not_tty.open();
  ASSERT_FALSE(o2);
  EXPECT_FALSE(is_absent(o2.error()));  // the file is there: retrying cannot help
  EXPECT_NE(o2.error().message.find("not a terminal"), std::string::npos) << o2.error().message;
  std::filesystem::remove(file);
  // unsupported baud
  PtyPair pty;
  TermiosTransport bad_baud(pty.path, 12345);
  const Status o3 = bad_baud.open();
  ASSERT_FALSE(o3);
  EXPECT_FALSE(is_absent(o3.error()));
  EXPECT_NE(o3.error().message.find("12345"), std::string::npos) << o3.error().message;
}

TEST(TermiosTransport, ReadOnClosedTransportIsAnError) {
  TermiosTransport t("/dev/null-not-opened", 921600);
  std::uint8_t buf[4];
  EXPECT_EQ(t.read(buf, monotonic_now()).status, IoStatus::kError);
  EXPECT_FALSE(t.is_open());
}

TEST(SerialPortTransport, NonexistentPortGivesAClearError) {
  SerialPortTransport t("/dev/ttyUSB-imurt-missing", 921600);
  const Status o = t.open();
  ASSERT_NO_FATAL_FAILURE(expect_missing_port(o, "/dev/ttyUSB-imurt-missing"));
  EXPECT_NE(o.error().message.find("does not exist"), std::string::npos) << o.error().message;
  EXPECT_FALSE(t.is_open());
}

TEST(SerialPortTransport, APtyIsRefusedWithAHint) {
  PtyPair pty;
  SerialPortTransport t(pty.path, 921600);
  const Status o = t.open();
  if (o) GTEST_SKIP() << "this libserialport opens ptys; nothing to check";
  EXPECT_FALSE(is_absent(o.error()));
  EXPECT_NE(o.error().message.find(pty.path), std::string::npos) << o.error().message;
}

TEST(TransportSelection, PtysAndLinksToThemUseTermios) {
  PtyPair pty;
  EXPECT_EQ(resolve_transport_kind(pty.path, TransportKind::kAuto), TransportKind::kTermios);
  const std::string link = ::testing::TempDir() + "imurt_link_test";
  std::filesystem::remove(link);
  std::filesystem::create_symlink(pty.path, link);
  EXPECT_EQ(resolve_transport_kind(link, TransportKind::kAuto), TransportKind::kTermios);
  EXPECT_EQ(resolve_transport_kind("/dev/ttyUSB0", TransportKind::kAuto), TransportKind::kSerialPort);
  EXPECT_EQ(resolve_transport_kind(pty.path, TransportKind::kSerialPort), TransportKind::kSerialPort);
  // the automatic transport opens the pty through the link
  auto t = make_serial_transport(link, 921600);
  const Status o = t->open();
  EXPECT_TRUE(o) << o.error().message;
  EXPECT_EQ(t->name(), link);
  const std::uint8_t b[] = {0x42};
  ASSERT_EQ(::write(pty.master, b, 1), 1);
  std::uint8_t buf[4];
  const IoResult r = t->read(buf, monotonic_now() + ms(500));
  EXPECT_EQ(r.status, IoStatus::kOk);
  EXPECT_EQ(buf[0], 0x42);
  std::filesystem::remove(link);
}

TEST(TransportSelection, SupportedBauds) {
  EXPECT_TRUE(is_supported_baud(921600));
  EXPECT_TRUE(is_supported_baud(9600));
  EXPECT_FALSE(is_supported_baud(1234));
}

TEST(SerialTransports, OpenErrorsReadTheSameForBothAndSayWhy) {
  EXPECT_EQ(open_error("/dev/ttyUSB3", ENOENT), "serial port /dev/ttyUSB3 does not exist");
  EXPECT_EQ(open_error("/dev/ttyUSB3", EACCES),
            "cannot open /dev/ttyUSB3: Permission denied (add the user to the dialout group, or see the udev rule in "
            "docs/daemon.md)");
  EXPECT_EQ(open_error("/dev/ttyUSB3", EBUSY),
            "cannot open /dev/ttyUSB3: Device or resource busy (another program has it open)");
  EXPECT_EQ(open_error("/dev/ttyUSB3", ENODEV),
            "cannot open /dev/ttyUSB3: No such device (no device behind it: unplugged?)");
  // Both implementations give the same message for a missing port.
  TermiosTransport t("/dev/ttyUSB-imurt-gone", 921600);
  SerialPortTransport s("/dev/ttyUSB-imurt-gone", 921600);
  const Status a = t.open(), b = s.open();
  ASSERT_FALSE(a);
  ASSERT_FALSE(b);
  EXPECT_EQ(a.error().message, b.error().message);
  EXPECT_EQ(a.error().code, b.error().code);
}

TEST(SerialTransports, APtyHasNoLatencyTimerAndIsLeftAlone) {
  PtyPair pty;
  const LatencyTimer lt = apply_latency_timer(pty.path, 1);
  EXPECT_FALSE(lt.present);
  EXPECT_EQ(describe(lt, 1), "");
  TermiosTransport t(pty.path, SerialOptions{921600, 1});
  ASSERT_TRUE(t.open());
  EXPECT_EQ(t.open_note(), "");
  // What describe() says of a timer, as the CLI prints it.
  EXPECT_EQ(describe(LatencyTimer{true, 16, 1, ""}, 1), "FTDI latency timer 16 ms -> 1 ms");
  EXPECT_EQ(describe(LatencyTimer{true, 1, 1, ""}, 1), "FTDI latency timer 1 ms");
  EXPECT_EQ(describe(LatencyTimer{true, 16, 16, "latency_timer: Permission denied"}, 1),
            "FTDI latency timer 16 ms (cannot set 1 ms: latency_timer: Permission denied)");
}

TEST(SerialTransports, UsbSerialNumberNamesAreResolvedAtOpenAndAbsentWhenUnplugged) {
  const auto plain = resolve_port_name("/dev/ttyUSB0");
  ASSERT_TRUE(plain);
  EXPECT_EQ(*plain, "/dev/ttyUSB0");
  const auto empty = resolve_port_name("usb:");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("needs a USB serial number"), std::string::npos) << empty.error().message;
  // No such adapter here: "absent", so a session keeps retrying until it is plugged in.
  auto t = make_serial_transport("usb:IMURT-NOT-PLUGGED", 921600);
  const Status o = t->open();
  ASSERT_FALSE(o);
  EXPECT_TRUE(is_absent(o.error())) << o.error().message;
  EXPECT_EQ(o.error().message,
            "no USB serial port with serial number IMURT-NOT-PLUGGED is plugged in (imurt ports lists them)");
  EXPECT_EQ(t->name(), "usb:IMURT-NOT-PLUGGED");
}
