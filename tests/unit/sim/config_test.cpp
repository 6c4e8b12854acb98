// YAML configuration: defaults, overrides, strict errors naming the line, column and key, round trip of the
// effective config.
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
  const imurt::Status v = validate(c);
  EXPECT_TRUE(v) << v.error().message;
}

TEST(SimConfig, OverridesApply) {
  SimConfig c = default_config();
  const imurt::Status s = apply_yaml(
      "seed: 42\nrate_hz: 400\nprofile: {type: multi-pose, poses: 36}\n"
      "acc: {noise_density: 0.02, b: [0.1, 0.2, 0.3], bias_instability: [{B: 1e-4, tau: 50}]}\n"
      "device: {transmit_mask: 0x5, precision: 16, radians: true}\n"
      "faults: {drop_xonxoff: true}\n",
      c);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.rate_hz, 400);
  EXPECT_EQ(c.profile.type, ProfileType::kMultiPose);
  EXPECT_EQ(c.profile.poses, 36);
  ASSERT_TRUE(apply_yaml("profile: {face_cycles: 4}\n", c));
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

TEST(SimConfig, ErrorsNameTheLineColumnAndKey) {
  struct Case {
    const char* yaml;
    const char* expect;  // after "x.yaml:"
  } cases[] = {
      {"acc: {nosie_density: 1}", "1:7: acc.nosie_density: unknown key (expected one of: T, K, b, noise_density,"},
      {"gyr: {noise_density: abc}", "1:22: gyr.noise_density: 'abc': expected a density in SI units in [0, 1]"},
      {"gyr: {noise_density: .nan}", "1:22: gyr.noise_density: '.nan': expected a density in SI units in [0, 1]"},
      {"acc: {K: [1, 2]}", "1:10: acc.K: expected a sequence of 3 numbers, got 2 elements"},
      {"profile: {type: spiral}",
       "1:17: profile.type: expected static, six-face, multi-pose or turntable, got 'spiral'"},
      {"device: {precision: 24}", "1:21: device.precision: expected 16 or 32"},
      {"device: {acc_range_g: 3}", "1:23: device.acc_range_g: '3': expected 2, 4, 8 or 16"},
      {"faults: {drop_xonxoff: maybe}", "1:24: faults.drop_xonxoff: expected true or false, got 'maybe'"},
      {"bogus: 1", "1:1: bogus: unknown key"},
      {"seed: -3", "1:7: seed: expected an unsigned integer"},
      {"acc: {T: [[2,0,0],[0,1,0],[0,0,1]]}", "1:12: acc.T[0][0]: '2': a diagonal element must be exactly 1"},
      {"acc:\n  K: [1, 0, 1]\n", "2:10: acc.K[1]: '0': expected a scale magnitude in [0.001, 1000]"},
      {"faults: {stall_s: 1}", "1:9: faults.stall_every_s: must be > stall_s when stalls are on"},
      {"acc: [1, 2", "1:1: not valid YAML"},
      {"- 1\n", "1:1: expected a mapping of configuration keys"},
      {"profile: {face_cycles: 0}", "1:24: profile.face_cycles: '0': expected a cycle count in [1, 1000]"},
      {"profile: {face_cycles: -2}", "1:24: profile.face_cycles: '-2': expected a cycle count in [1, 1000]"},
  };
  for (const Case& k : cases) {
    SimConfig c = default_config();
    const SimConfig before = c;
    const imurt::Status s = apply_yaml(k.yaml, c, "x.yaml");
    ASSERT_FALSE(s) << k.yaml;
    const std::string& err = s.error().message;
    EXPECT_EQ(err.rfind(std::string("x.yaml:") + k.expect, 0), 0u) << "got: " << err;
    EXPECT_EQ(c.seed, before.seed);  // untouched on error
    EXPECT_EQ(c.acc.K, before.acc.K);
  }
}

TEST(SimConfig, MissingFileIsAClearError) {
  const auto c = load_sim_config("/nonexistent/sim.yaml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().message, "/nonexistent/sim.yaml: cannot open for reading: No such file or directory");
}

TEST(SimConfig, EffectiveYamlWritesFloatsPyYamlReads) {
  SimConfig c = default_config();
  c.acc.random_walk = 1e-5;
  c.faults.drop_rate = 1e-4;
  const std::string y = to_yaml(c);
  EXPECT_NE(y.find("random_walk: 1.0e-05\n"), std::string::npos) << y;
  EXPECT_NE(y.find("drop_rate: 1.0e-04\n"), std::string::npos) << y;
  EXPECT_NE(y.find("random_walk: 9.5e-06\n"), std::string::npos) << y;  // the gyroscope's: a dot already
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
  const imurt::Status s = apply_yaml(y, d);
  ASSERT_TRUE(s) << s.error().message << "\n" << y;
  EXPECT_EQ(to_yaml(d), y);
  EXPECT_EQ(d.acc.T, c.acc.T);
  EXPECT_EQ(d.gyr.K, c.gyr.K);
  EXPECT_EQ(d.device.transmit_mask, 0x1FFFFu);
  EXPECT_EQ(d.profile.type, ProfileType::kTurntable);
  EXPECT_EQ(d.faults.clock_drift_ppm, -12.5);
}
