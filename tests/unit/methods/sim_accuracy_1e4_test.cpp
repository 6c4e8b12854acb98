// The issue's last accuracy figure (label accuracy, release only; docs/calibration.md, "Accelerometer misalignment
// and scale to 1e-4"): with the IG1 noise (acc N 9.1e-3 m/s^2/sqrt(Hz), bias random walk K 1.98e-4), the repeated
// six-face protocol gives all accelerometer misalignment and scale errors below 1e-4 in >= 48 of 50 seeded
// simulator runs, the bias within 2e-3 m/s^2 of the bias the record saw, and honest sigmas (the true error within 3
// reported sigmas in >= 95 % of the runs, for every parameter). The multi-pose protocol that does the same takes ~4 h
// per record and minutes of CPU: sim_honesty_slow_test.cpp (label slow). Seeds run on two threads; nothing here
// measures time.
#include <gtest/gtest.h>

#include "coverage.hpp"

// Six-face, the sequence repeated: 20 times the six faces, each held 20 s (rotations of 3 s), ~46 min. All 9
// elements of T K (6 misalignments, 3 scales) count.
TEST(SimAccuracy1e4, SixFaceRepeatedFiftySeeds) {
  const auto c = coverage::run_six_face(50, 20, 20.0, 7000, 2);
  std::printf("%s", c.text.c_str());
  EXPECT_EQ(c.failed, 0) << c.text;
  EXPECT_GE(c.acc_within, 48) << c.text;
  EXPECT_LT(c.acc_bias_max_err, 2e-3) << c.text;
  EXPECT_GE(c.worst_param, 0.95) << c.text;
}
