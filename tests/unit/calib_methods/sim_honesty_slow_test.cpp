// The honesty test (label slow, outside the default run): over 50 seeded simulator runs with the IG1 noise,
// the true error of every parameter lies within 3 reported sigmas in at least 95 % of the runs.
#include <gtest/gtest.h>

#include "coverage.hpp"

TEST(SimHonestySlow, FiftySeedsThreeSigmaCoverAtLeast95Percent) {
  const auto c = coverage::run(50, 40, 1000);
  std::printf("%s", c.text.c_str());
  EXPECT_GE(c.worst_param, 0.95) << c.text;
}
