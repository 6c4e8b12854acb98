// The local socket's JSON lines: what format_* writes, parse_* reads back exactly; anything else is refused.
#include <gtest/gtest.h>

#include "imurt/daemon/json_lines.hpp"

using namespace imurt;

TEST(DaemonJsonLines, ImuLinesRoundTripEveryFloatBit) {
  daemon::ImuLine l;
  l.ros_namespace = "robot/imu";
  l.seq = 4294967295u;
  l.stamp_ns = 1765900000123456789;
  l.gyr = {static_cast<float>(0.1), -1e-7f, 3.5f};
  l.acc = {9.80665f, -0.0f, 1e-30f};
  const std::string text = daemon::format_imu_line(l);
  EXPECT_EQ(text.rfind("{\"class\":\"imu\",\"ns\":\"robot/imu\",\"seq\":4294967295,\"stamp\":1765900000123456789,", 0),
            0u)
      << text;
  EXPECT_EQ(text.back(), '\n');
  const auto back = daemon::parse_imu_line(text.substr(0, text.size() - 1));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->ros_namespace, l.ros_namespace);
  EXPECT_EQ(back->seq, l.seq);
  EXPECT_EQ(back->stamp_ns, l.stamp_ns);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(static_cast<float>(back->gyr[i]), static_cast<float>(l.gyr[i]));
    EXPECT_EQ(static_cast<float>(back->acc[i]), static_cast<float>(l.acc[i]));
  }
  EXPECT_FALSE(daemon::parse_imu_line("{\"class\":\"diag\",\"ns\":\"imu\"}"));
  EXPECT_FALSE(daemon::parse_imu_line("{\"class\":\"imu\",\"ns\":\"imu\",\"seq\":1}"));
}

TEST(DaemonJsonLines, DiagLinesRoundTripWithEscapes) {
  ros2::DiagnosticStatus s;
  s.level = ros2::Level::kWarn;
  s.message = "3 samples dropped \"now\"\\ \n";
  s.values = {{"rate_hz", "100"}, {"calibration_file", "/etc/imurt/a b.yaml"}, {"empty", ""}};
  const std::string text = daemon::format_diag_line("imu", s);
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line: control characters are escaped";
  const auto back = daemon::parse_diag_line(text.substr(0, text.size() - 1));
  ASSERT_TRUE(back) << text;
  EXPECT_EQ(back->ros_namespace, "imu");
  EXPECT_EQ(back->level, "WARN");
  EXPECT_EQ(back->message, s.message);
  ASSERT_EQ(back->values.size(), 3u);
  EXPECT_EQ(back->values[1].key, "calibration_file");
  EXPECT_EQ(back->values[1].value, "/etc/imurt/a b.yaml");
  EXPECT_EQ(back->values[2].value, "");
  EXPECT_FALSE(daemon::parse_diag_line(text.substr(0, text.size() - 3)));  // truncated
}
