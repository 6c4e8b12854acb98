#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>
#include <random>

#include "imurt/core/types.hpp"
#include "imurt/corrector/model.hpp"

namespace {

using imurt::corrector::FloatCorrector;
using imurt::corrector::ImuCalibration;

TEST(Core, MonotonicClockAdvances) {
  const auto a = imurt::monotonic_now();
  const auto b = imurt::monotonic_now();
  EXPECT_GT(a, 0);
  EXPECT_GE(b, a);
}

TEST(FloatCorrector, IdentityByDefault) {
  imurt::ImuSample s;
  s.acc = {1.5f, -2.0f, 9.81f};
  s.gyr = {0.1f, 0.2f, -0.3f};
  const auto before = s;
  FloatCorrector{}(s);
  EXPECT_EQ(s.acc, before.acc);
  EXPECT_EQ(s.gyr, before.gyr);
  EXPECT_TRUE(s.flags & imurt::kFlagCorrected);
}

TEST(FloatCorrector, MatchesModelAndInverts) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  ImuCalibration cal;
  cal.acc.T << 1, -0.01, 0.02, 0, 1, -0.005, 0, 0, 1;
  cal.acc.K << 1.01, 0.99, 1.002;
  cal.acc.b << 0.1, -0.2, 0.05;
  cal.gyr.T << 1, 0.003, -0.002, 0.001, 1, 0.004, -0.002, 0.001, 1;
  cal.gyr.K << 0.98, 1.03, 1.0;
  cal.gyr.b << 0.01, -0.02, 0.003;
  const FloatCorrector corr(cal);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d ra(10 * u(rng), 10 * u(rng), 10 * u(rng));
    const Eigen::Vector3d rg(5 * u(rng), 5 * u(rng), 5 * u(rng));
    imurt::ImuSample s;
    s.acc = {float(ra.x()), float(ra.y()), float(ra.z())};
    s.gyr = {float(rg.x()), float(rg.y()), float(rg.z())};
    corr(s);
    const Eigen::Vector3d ea = cal.acc.apply(ra), eg = cal.gyr.apply(rg);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(s.acc[k], ea(k), 1e-4);
      EXPECT_NEAR(s.gyr[k], eg(k), 1e-5);
    }
    EXPECT_LT((cal.acc.invert(ea) - ra).norm(), 1e-9);
  }
}

TEST(FloatCorrector, VectorPathIsBitIdenticalToScalarReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int c = 0; c < 20; ++c) {
    ImuCalibration cal;
    cal.acc.T << 1, 0.02 * u(rng), 0.02 * u(rng), 0, 1, 0.02 * u(rng), 0, 0, 1;
    cal.acc.K << 1 + 0.05 * u(rng), 1 + 0.05 * u(rng), 1 + 0.05 * u(rng);
    cal.acc.b << 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng);
    cal.gyr.T << 1, 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng), 1, 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng), 1;
    cal.gyr.K << 1 + 0.05 * u(rng), 1 + 0.05 * u(rng), 1 + 0.05 * u(rng);
    cal.gyr.b << 0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng);
    const FloatCorrector corr(cal);
    for (int i = 0; i < 500; ++i) {
      imurt::ImuSample s;
      s.sequence = static_cast<std::uint32_t>(i);
      s.acc_counts = {1, -2, 3};
      s.gyr_counts = {-4, 5, -6};
      for (int k = 0; k < 3; ++k) {
        s.acc[k] = static_cast<float>(40 * u(rng));
        s.gyr[k] = static_cast<float>(35 * u(rng));
      }
      imurt::ImuSample v = s, r = s;
      corr(v);
      corr.correct_scalar(r);
      EXPECT_EQ(0, std::memcmp(&v, &r, sizeof v)) << "calibration " << c << " sample " << i;
      // Neighbouring fields are untouched by the vector stores.
      EXPECT_EQ(v.acc_counts, s.acc_counts);
      EXPECT_EQ(v.gyr_counts, s.gyr_counts);
      EXPECT_EQ(v.sensor_ticks, s.sensor_ticks);
    }
  }
}

}  // namespace
