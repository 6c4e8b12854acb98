// Rule 2 on the simulator's YAML (docs/reliability.md, "Numeric flags and config values"): every numeric key of the
// effective configuration (to_yaml of the defaults, so a key added later is covered) refuses NaN, inf, +-1e300 and
// a word, naming the key; and a key that is not given keeps its default (never inferred from an invalid value).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "imurt/sim/config.hpp"

using namespace imurt::sim;

namespace {

bool numeric(const std::string& s) {
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

// Every numeric scalar of n, with its key path as the errors spell it ("acc.T[0][1]", "device.valid_rates[2]").
void leaves(YAML::Node n, const std::string& key, const std::function<void(YAML::Node&, const std::string&)>& f) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it)
      leaves(it->second, key.empty() ? it->first.as<std::string>() : key + "." + it->first.as<std::string>(), f);
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) leaves(n[i], key + "[" + std::to_string(i) + "]", f);
  } else if (n.IsScalar() && numeric(n.Scalar())) {
    f(n, key);
  }
}

}  // namespace

TEST(SimConfigRanges, EveryNumericKeyRefusesNonFiniteHugeAndWordsNamingTheKey) {
  SimConfig with_bi = default_config();
  with_bi.acc.bias_instability.push_back({1e-4, 50});  // so that B and tau are leaves too
  const std::string base = to_yaml(with_bi);
  std::vector<std::string> keys;
  leaves(YAML::Load(base), "", [&](const YAML::Node&, const std::string& key) { keys.push_back(key); });
  ASSERT_GT(keys.size(), 60u);
  int cases = 0;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    for (const char* bad : {".nan", ".inf", "-.inf", "1e300", "-1e300", "abc"}) {
      YAML::Node doc = YAML::Load(base);
      std::size_t i = 0;
      leaves(doc, "", [&](YAML::Node& n, const std::string&) {
        if (i++ == k) n = bad;
      });
      YAML::Emitter e;
      e << doc;
      SimConfig c = default_config();
      const imurt::Status s = apply_yaml(e.c_str(), c, "sim.yaml");
      ASSERT_FALSE(s) << keys[k] << " = " << bad << " was accepted";
      EXPECT_NE(s.error().message.find(keys[k]), std::string::npos)
          << keys[k] << " = " << bad << ": " << s.error().message;
      EXPECT_NE(s.error().message.find("sim.yaml:"), std::string::npos) << s.error().message;
      ++cases;
    }
  }
  std::printf("[ catalogue ] simulator config: %zu numeric keys, %d cases\n", keys.size(), cases);
}

// The ranges are the ones sim::limits states (a sample of keys; messages name the range).
TEST(SimConfigRanges, MessagesStateTheRange) {
  struct Case {
    const char* yaml;
    const char* says;
  };
  const Case cases[] = {
      {"rate_hz: 0", "sim.yaml:1:10: rate_hz: '0': expected a rate in Hz in [0.1, 10000]"},
      {"duration_s: -2", "duration_s: '-2': expected seconds in [0, 1e7], or -1 for the profile's length"},
      {"gravity: 1", "gravity: '1': expected a site gravity in m/s^2 in [9.7, 9.9]"},
      {"profile: {face_cycles: 0}", "profile.face_cycles: '0': expected a cycle count in [1, 1000]"},
      {"profile: {poses: 1.5}", "profile.poses: '1.5': expected a pose count in [1, 10000]"},
      {"acc: {noise_density: -1e-3}", "acc.noise_density: '-1e-3': expected a density in SI units in [0, 1]"},
      {"gyr: {K: [1, 0, 1]}", "gyr.K[1]: '0': expected a scale magnitude in [0.001, 1000]"},
      {"faults: {drop_rate: 2}", "faults.drop_rate: '2': expected a probability in [0, 1]"},
      {"faults: {garbage_max_bytes: 0}", "faults.garbage_max_bytes: '0': expected a byte count in [1, 4096]"},
      {"device: {gyr_i_rad_scale16: 0}", "device.gyr_i_rad_scale16: '0': expected a 16-bit scale in [1, 100000]"},
      {"acc: {bias_instability: [{B: 1e-4}]}", "acc.bias_instability[0].tau: missing, expected a correlation time"},
  };
  for (const Case& c : cases) {
    SimConfig cfg = default_config();
    const imurt::Status s = apply_yaml(c.yaml, cfg, "sim.yaml");
    ASSERT_FALSE(s) << c.yaml;
    EXPECT_NE(s.error().message.find(c.says), std::string::npos) << c.yaml << ": " << s.error().message;
  }
}
