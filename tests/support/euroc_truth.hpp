// EuRoC CSV output (`imurt stream`, `imurt replay`) read back and checked against the simulator's truth rows of a
// CAN run (one row per cycle: `sent` says whether the cycle went out whole). Header-only; needs GoogleTest.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "imurt/core/types.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "wire_truth.hpp"

namespace imurt::test {

/// Every row of a EuRoC CSV as a sample: sensor_time_ns, gyr (rad/s), acc (m/s^2), kFlagCorrected. The header must
/// be the one imurt writes (a failure is recorded otherwise).
inline std::vector<ImuSample> read_euroc_csv(const std::string& path) {
  std::vector<ImuSample> got;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, pipeline::kEurocCsvHeader) << path;
  while (std::getline(in, line)) {
    ImuSample x;
    long long t = 0;
    if (std::sscanf(line.c_str(), "%lld,%g,%g,%g,%g,%g,%g", &t, &x.gyr[0], &x.gyr[1], &x.gyr[2], &x.acc[0], &x.acc[1],
                    &x.acc[2]) != 7) {
      ADD_FAILURE() << path << ": not a EuRoC row: " << line;
      continue;
    }
    x.sensor_time_ns = t;
    x.flags = kFlagCorrected;
    got.push_back(x);
  }
  return got;
}

/// Every sent truth row once, in order, with its values (float-equal: the CSV prints them round-trip); sensor time
/// strictly increasing.
inline void expect_rows_match_sent_truth(const std::vector<ImuSample>& got, const std::vector<WireTruthRow>& truth,
                                         const std::string& what) {
  std::vector<WireTruthRow> sent;
  for (const auto& t : truth) {
    if (t.sent) sent.push_back(t);
  }
  ASSERT_EQ(got.size(), sent.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(got[i].acc[static_cast<std::size_t>(k)], sent[i].acc[k]) << what << " row " << i;
      EXPECT_FLOAT_EQ(got[i].gyr[static_cast<std::size_t>(k)], sent[i].gyr[k]) << what << " row " << i;
    }
    if (i > 0) {
      EXPECT_GT(got[i].sensor_time_ns, got[i - 1].sensor_time_ns) << what << " row " << i;
    }
  }
}

}  // namespace imurt::test
