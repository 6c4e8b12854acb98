// YAML configuration: defaults, overrides, strict errors naming the key, round trip of the effective config.
#include <gtest/gtest.h>

#include "imurt/sim/config.hpp"

using namespace imurt::sim;

TEST(SimConfig, DefaultsAreTheIg1Figures) {
  const SimConfig c = default_config();
  EXPECT_DOUBLE_EQ(c.gyr.noise_density, 2.35e-4);
  EXPECT_DOUBLE_EQ(c.gyr.random_walk, 9.5e-6);
  EXPECT_DOUBLE_EQ(c.acc.noise_density, 9.1e-3);
  EXPECT_DOUBLE_EQ(c.acc.random_walk, 1.98e-4);
  EXPECT_DOUBLE_EQ(c.gravity, 9.80665);
  EXPECT_EQ(c.acc.T(1, 0), 0.0);  // upper triangular
  std::string err;
  EXPECT_TRUE(validate(c, err)) << err;
}

TEST(SimConfig, OverridesApply) {
  SimConfig c = default_config();
  std::string err;
  ASSERT_TRUE(apply_yaml("seed: 42\nrate_hz: 400\nprofile: {type: multi-pose, poses: 36}\n"
                         "acc: {noise_density: 0.02, b: [0.1, 0.2, 0.3], bias_instability: [{B: 1e-4, tau: 50}]}\n"
                         "device: {transmit_mask: 0x5, precision: 16, radians: true}\n"
                         "faults: {drop_xonxoff: true}\n",
                         c, err))
      << err;
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.rate_hz, 400);
  EXPECT_EQ(c.profile.type, ProfileType::kMultiPose);
  EXPECT_EQ(c.profile.poses, 36);
  ASSERT_TRUE(apply_yaml("profile: {face_cycles: 4}\n", c, err)) << err;
  EXPECT_EQ(c.profile.face_cycles, 4);
  EXPECT_EQ(c.profile.poses, 36);  // untouched
  EXPECT_EQ(c.acc.noise_density, 0.02);
  EXPECT_EQ(c.acc.b(2), 0.3);
  ASSERT_EQ(c.acc.bias_instability.size(), 1u);
  EXPECT_EQ(c.acc.bias_instability[0].tau, 50);
  EXPECT_EQ(c.device.transmit_mask, 5u);
  EXPECT_FALSE(c.device.precision32);
  EXPECT_TRUE(c.device.radians);
  EXPECT_TRUE(c.faults.drop_xonxoff);
}

TEST(SimConfig, ErrorsNameTheKey) {
  struct Case {
    const char* yaml;
    const char* expect;
  } cases[] = {
      {"acc: {nosie_density: 1}", "acc.nosie_density: unknown key"},
      {"gyr: {noise_density: abc}", "gyr.noise_density: expected a number, got 'abc'"},
      {"acc: {K: [1, 2]}", "acc.K: expected a sequence of 3 numbers"},
      {"profile: {type: spiral}", "profile.type: expected static"},
      {"device: {precision: 24}", "device.precision: expected 16 or 32"},
      {"device: {acc_range_g: 3}", "device.acc_range_g: expected 2, 4, 8 or 16"},
      {"faults: {drop_xonxoff: maybe}", "faults.drop_xonxoff: expected true or false"},
      {"bogus: 1", "bogus: unknown key"},
      {"seed: -3", "seed: expected an unsigned integer"},
      {"acc: {T: [[2,0,0],[0,1,0],[0,0,1]]}", "acc.T: diagonal must be exactly 1"},
      {"acc: [1, 2", "YAML syntax error at line"},
      {"profile: {face_cycles: 0}", "profile.face_cycles: must be >= 1"},
      {"profile: {face_cycles: -2}", "profile.face_cycles: expected an unsigned integer <= 100000, got '-2'"},
  };
  for (const Case& k : cases) {
    SimConfig c = default_config();
    const SimConfig before = c;
    std::string err;
    EXPECT_FALSE(apply_yaml(k.yaml, c, err, "x.yaml")) << k.yaml;
    EXPECT_NE(err.find(std::string("x.yaml: ") + k.expect), std::string::npos) << "got: " << err;
    EXPECT_EQ(c.seed, before.seed);  // untouched on error
    EXPECT_EQ(c.acc.K, before.acc.K);
  }
}

TEST(SimConfig, MissingFileIsAClearError) {
  SimConfig c;
  std::string err;
  EXPECT_FALSE(load_sim_config("/nonexistent/sim.yaml", c, err));
  EXPECT_EQ(err, "/nonexistent/sim.yaml: cannot open for reading");
}

TEST(SimConfig, EffectiveYamlRoundTrips) {
  SimConfig c = default_config();
  c.acc.bias_instability = {{2e-4, 30}};
  c.device.transmit_mask = 0x1FFFF;
  c.profile.type = ProfileType::kTurntable;
  c.faults.clock_drift_ppm = -12.5;
  const std::string y = to_yaml(c);
  SimConfig d = default_config();
  d.seed = 99;
  std::string err;
  ASSERT_TRUE(apply_yaml(y, d, err)) << err << "\n" << y;
  EXPECT_EQ(to_yaml(d), y);
  EXPECT_EQ(d.acc.T, c.acc.T);
  EXPECT_EQ(d.gyr.K, c.gyr.K);
  EXPECT_EQ(d.device.transmit_mask, 0x1FFFFu);
  EXPECT_EQ(d.profile.type, ProfileType::kTurntable);
  EXPECT_EQ(d.faults.clock_drift_ppm, -12.5);
}
