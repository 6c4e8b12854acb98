// candump -L log lines: the examples of can-utils' format, round trips, and refusals that say what was expected.
#include <gtest/gtest.h>

#include <string>

#include "imurt/can/candump.hpp"

using namespace imurt;
using can::Frame;
using can::LineStatus;

namespace {
LineStatus parse(const std::string& line, Frame& f) {
  std::string_view iface;
  return can::parse_line(line, f, iface);
}
std::string format(const Frame& f, Nanoseconds t, const char* iface = "can0") {
  char buf[can::kMaxLineSize];
  const std::size_t n = can::format_line(f, t, iface, buf, sizeof buf);
  return std::string(buf, n);
}
}  // namespace

TEST(Candump, StandardFrame) {
  Frame f;
  std::string_view iface;
  ASSERT_EQ(can::parse_line("(1436509052.249713) vcan0 181#E80318FC00006400\n", f, iface), LineStatus::kFrame);
  EXPECT_EQ(iface, "vcan0");
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_FALSE(f.ext || f.rtr || f.err);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[1], 0x03);
  EXPECT_EQ(f.data[7], 0x00);
  EXPECT_EQ(f.rx_time_ns, 1436509052249713000LL);
}

TEST(Candump, ExtendedRemoteErrorAndNanoseconds) {
  Frame f;
  ASSERT_EQ(parse("(0000000001.000000000)  can1 1ABCDEF0#0102", f), LineStatus::kFrame);
  EXPECT_TRUE(f.ext);
  EXPECT_EQ(f.id, 0x1ABCDEF0u);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.rx_time_ns, 1'000'000'000LL);
  ASSERT_EQ(parse("(1.000001) can0 123#R", f), LineStatus::kFrame);
  EXPECT_TRUE(f.rtr);
  EXPECT_EQ(f.len, 0);
  ASSERT_EQ(parse("(1.000001) can0 123#R8", f), LineStatus::kFrame);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(parse("(1.000001) can0 20000040#0000000000000000", f), LineStatus::kFrame);
  EXPECT_TRUE(f.err);
  EXPECT_FALSE(f.ext);
  EXPECT_EQ(f.id, 0x40u);
  ASSERT_EQ(parse("(1.000001) can0 123#11.22.33 R", f), LineStatus::kFrame);  // separators, candump -x direction
  EXPECT_EQ(f.len, 3);
  ASSERT_EQ(parse("(1.000001) can0 123#", f), LineStatus::kFrame);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(parse("   ", f), LineStatus::kBlank);
}

TEST(Candump, RefusalsSayWhatWasExpected) {
  Frame f;
  EXPECT_EQ(parse("(1.000001) can0 123##1112233", f), LineStatus::kCanFd);
  EXPECT_EQ(parse("(1.000001) can0 12345#11:22:12345678#00", f), LineStatus::kCanXl);
  EXPECT_EQ(parse("1.000001 can0 123#00", f), LineStatus::kBadTimestamp);
  EXPECT_EQ(parse("(1.0001) can0 123#00", f), LineStatus::kBadTimestamp);
  // seconds whose nanoseconds overflow an int64, and a fraction of 40 digits (found by fuzz_candump: UBSan)
  EXPECT_EQ(parse("(179745080899.741392) can0 123#00", f), LineStatus::kBadTimestamp);
  EXPECT_EQ(parse("(1.0000000000000000000000000000000000000001) can0 123#00", f), LineStatus::kBadTimestamp);
  ASSERT_EQ(parse("(9223372035.999999) can0 123#00", f), LineStatus::kFrame);
  EXPECT_EQ(f.rx_time_ns, 9'223'372'035'999'999'000LL);
  EXPECT_EQ(parse("(1.000001)", f), LineStatus::kBadInterface);
  // longer than IFNAMSIZ - 1, a NUL, a control byte, a byte above ASCII (found by fuzz_candump: not round-trippable)
  EXPECT_EQ(parse("(1.000001) can0123456789abc 123#00", f), LineStatus::kBadInterface);
  EXPECT_EQ(parse(std::string("(1.000001) ca\0n 123#00", 22), f), LineStatus::kBadInterface);
  EXPECT_EQ(parse("(1.000001) ca\x01n 123#00", f), LineStatus::kBadInterface);
  EXPECT_EQ(parse("(1.000001) can\xff 123#00", f), LineStatus::kBadInterface);
  EXPECT_EQ(parse("(1.000001) can0123456789ab 123#00", f), LineStatus::kFrame);  // 15 bytes: the longest
  EXPECT_EQ(parse("(1.000001) can0 12#00", f), LineStatus::kBadId);
  EXPECT_EQ(parse("(1.000001) can0 12G#00", f), LineStatus::kBadId);
  EXPECT_EQ(parse("(1.000001) can0 A16#00", f), LineStatus::kBadId);  // a standard id has 11 bits
  EXPECT_EQ(parse("(1.000001) can0 7FF#00", f), LineStatus::kFrame);
  EXPECT_EQ(parse("(1.000001) can0 123#0", f), LineStatus::kBadData);
  EXPECT_EQ(parse("(1.000001) can0 123#001122334455667788", f), LineStatus::kBadData);
  EXPECT_EQ(parse("(1.000001) can0 123#R9", f), LineStatus::kBadData);
  EXPECT_EQ(parse("(1.000001) can0 123#00 junk", f), LineStatus::kTrailing);
  EXPECT_NE(std::string(can::describe(LineStatus::kCanFd)).find("CAN FD"), std::string::npos);
}

TEST(Candump, FormatIsCandumpsAndRoundTrips) {
  Frame f;
  f.id = 0x515;
  f.len = 8;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01, 0x0a, 0xff};
  EXPECT_EQ(format(f, 1436509052249713999LL), "(1436509052.249713) can0 515#DEADBEEF00010AFF\n");
  EXPECT_EQ(format(f, 5'000'000LL), "(0000000000.005000) can0 515#DEADBEEF00010AFF\n");
  Frame e;
  e.err = true;
  e.id = can::kErrBusOff;
  e.len = 8;
  EXPECT_EQ(format(e, 0), "(0000000000.000000) can0 20000040#0000000000000000\n");
  Frame r;
  r.rtr = true;
  r.id = 0x12345;
  r.ext = true;
  r.len = 2;
  EXPECT_EQ(format(r, 0), "(0000000000.000000) can0 00012345#R2\n");
  for (const Frame& x : {f, e, r}) {
    Frame back;
    ASSERT_EQ(parse(format(x, 1'700'000'000'123456000LL), back), LineStatus::kFrame);
    EXPECT_EQ(back.id, x.id);
    EXPECT_EQ(back.ext, x.ext);
    EXPECT_EQ(back.rtr, x.rtr);
    EXPECT_EQ(back.err, x.err);
    EXPECT_EQ(back.len, x.len);
    if (!x.rtr) {
      EXPECT_EQ(back.data, x.data);
    }
    EXPECT_EQ(back.rx_time_ns, 1'700'000'000'123456000LL);
  }
  char small[8];
  EXPECT_EQ(can::format_line(f, 0, "can0", small, sizeof small), 0u);
  char buf[can::kMaxLineSize];
  EXPECT_EQ(can::format_line(f, 0, "a_very_long_interface_name", buf, sizeof buf), 0u);
}
