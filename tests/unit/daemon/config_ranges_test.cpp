// Rule 2 on imurtd's configuration (docs/reliability.md, "Numeric flags and config values"): every numeric key
// refuses NaN, inf, +-1e300, a word, a negative, zero where zero is out, a value above its range and a fraction
// where an integer is expected, naming file:line:column, the key and what was expected.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "imurt/daemon/config.hpp"

using namespace imurt;

namespace {

struct Key {
  std::string path;                  // the key as the message names it
  std::string before, after;         // the document around the value
  std::string valid;                 // a value the key accepts (the document is valid with it)
  std::vector<std::string> invalid;  // besides the classes every key gets
};

}  // namespace

TEST(DaemonConfigRanges, EveryNumericKeyRefusesTheInvalidClassesNamingTheKey) {
  const std::string imu = "imus:\n  - port: /dev/a\n    ";
  const std::string rec = imu + "recording: {directory: /tmp, ";
  const std::string noise_tail = "], accel: [1e-3, 1e-3, 1e-3]}\n";
  const std::vector<Key> keys = {
      {"imus[0].rate", imu + "rate: ", "\n", "100", {"0", "1001", "1.5"}},
      {"imus[0].baud", imu + "baud: ", "\n", "921600", {"0", "115201", "1.5"}},
      {"imus[0].rt_priority", imu + "rt_priority: ", "\n", "0", {"100", "1.5"}},
      {"imus[0].cpu", imu + "cpu: ", "\n", "-1", {"-2", "4096", "1.5"}},
      {"imus[0].threads", imu + "threads: ", "\n", "2", {"0", "3", "1.5"}},
      {"imus[0].read_period_ms", imu + "read_period_ms: ", "\n", "0", {"101", "1.5"}},
      {"imus[0].noise.gyro[0]", imu + "noise: {gyro: [", ", 1e-4, 1e-4" + noise_tail, "1e-4", {"0", "2"}},
      {"imus[0].noise.accel[2]",
       imu + "noise: {gyro: [1e-4, 1e-4, 1e-4], accel: [1e-3, 1e-3, ",
       "]}\n",
       "1e-3",
       {"0", "11"}},
      {"imus[0].recording.max_file_bytes", rec + "max_file_bytes: ", "}\n", "4096", {"0", "4095", "1.5"}},
      {"imus[0].recording.max_file_seconds", rec + "max_file_seconds: ", "}\n", "60", {"0", "1e8"}},
      {"imus[0].recording.max_files", rec + "max_files: ", "}\n", "3", {"0", "100001", "1.5"}},
      {"publication.domain_id", imu + "\npublication: {domain_id: ", "}\n", "0", {"233", "1.5"}},
      {"publication.depth", imu + "\npublication: {depth: ", "}\n", "10", {"0", "100001", "1.5"}},
  };
  int cases = 0;
  for (const Key& k : keys) {
    std::vector<std::string> values = {".nan", ".inf", "-.inf", "1e300", "-1e300", "abc", "-1"};
    values.insert(values.end(), k.invalid.begin(), k.invalid.end());
    const auto good = daemon::parse_config(k.before + k.valid + k.after, "cfg.yaml");
    ASSERT_TRUE(good) << k.path << " = " << k.valid << ": " << good.error().message;
    for (const std::string& v : values) {
      if (k.path == "imus[0].cpu" && v == "-1") continue;  // -1: no pinning
      const auto c = daemon::parse_config(k.before + v + k.after, "cfg.yaml");
      ASSERT_FALSE(c) << k.path << " = " << v << " was accepted";
      const std::string& m = c.error().message;
      EXPECT_EQ(m.rfind("cfg.yaml:", 0), 0u) << m;
      EXPECT_NE(m.find(k.path + ": "), std::string::npos) << k.path << " = " << v << ": " << m;
      EXPECT_NE(m.find("expected"), std::string::npos) << m;
      ++cases;
    }
  }
  std::printf("[ catalogue ] daemon config: %zu numeric keys, %d cases\n", keys.size(), cases);
}
