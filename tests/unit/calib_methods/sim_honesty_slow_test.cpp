// The honesty test (label slow, outside the default run): over 50 seeded simulator runs with the IG1 noise,
// the true error of every parameter lies within 3 reported sigmas in at least 95 % of the runs.
#include <gtest/gtest.h>

#include "coverage.hpp"

TEST(SimHonestySlow, FiftySeedsThreeSigmaCoverAtLeast95Percent) {
  const auto c = coverage::run(50, 40, 1000);
  std::printf("%s", c.text.c_str());
  EXPECT_GE(c.worst_param, 0.95) << c.text;
}

// The high-accuracy protocol (docs/calibration.md: 200 poses held 24-36 s, ~105 min; the automatic default fits a
// drifting acc bias with knots ~300 s apart): the reported sigmas of all 18 parameters stay honest with the drift
// model, and the fraction of runs whose 6 acc misalignment / scale errors are all below 1e-4 stays at its measured
// level (28 of 50 with the drift model; 0 of 50 with a constant bias, see the docs). The gyro sigmas need the knots'
// uncertainty propagated through the gravity directions (without it: 0.94 on gyro g_xy and s_y).
TEST(SimHonestySlow, HighAccuracyProtocolDriftModelHonestAndWithin1e4) {
  coverage::Protocol p;
  p.hold_min_s = 24;
  p.hold_max_s = 36;
  const auto c = coverage::run(50, 200, 5000, p);
  std::printf("%s", c.text.c_str());
  EXPECT_GE(c.worst_param, 0.95) << c.text;
  EXPECT_GE(c.acc_all_within_1e4, 0.4) << c.text;
}
