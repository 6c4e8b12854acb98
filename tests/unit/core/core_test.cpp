#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "imurt/calib/model.hpp"
#include "imurt/types.hpp"

namespace {

using imurt::calib::FloatCorrector;
using imurt::calib::ImuCalibration;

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

}  // namespace
