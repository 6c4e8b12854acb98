// Allan estimators, EDF/intervals and the noise fit on simulated data with known truth.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "imurt/allan/analysis.hpp"
#include "noise_gen.hpp"

namespace imurt::allan {
namespace {

using test::AxisTruth;
using test::NoiseGen;

AllanResult run(std::uint64_t seed, double rate, double seconds, const std::array<AxisTruth, kAxes>& truth,
                const AnalysisConfig& cfg = {}) {
  NoiseGen gen(seed, 1.0 / rate, truth);
  AllanAccumulator acc(cfg.grid);
  const auto n = static_cast<std::uint64_t>(rate * seconds);
  for (std::uint64_t i = 0; i < n; ++i) acc.add(gen.next());
  AllanSums sums;
  acc.copy_sums(sums);
  return analyze_sums(sums, 1.0 / rate, cfg);
}

TEST(AllanStats, Sp1065EdfAndChiSquare) {
  // White FM, N = 1025 phase points, m = 4: [3*1024/8 - 2*1023/1025] * 64/69 (SP 1065 Table 5).
  EXPECT_NEAR(edf_overlapping(NoiseAlpha::kWhiteFM, 1025, 4), (384.0 - 2.0 * 1023 / 1025) * 64.0 / 69.0, 1e-9);
  // Random walk FM reduces to about N/m * (1 - 3m/N + 4m^2/N^2) for large N.
  EXPECT_NEAR(edf_overlapping(NoiseAlpha::kRandomWalkFM, 1e6 + 1, 1e5), 10 * 0.74, 0.02);
  EXPECT_NEAR(edf_overlapping(NoiseAlpha::kFlickerFM, 1e6, 1000), 5e12 / (4000 * (1e6 + 3000)), 1e-6);
  EXPECT_NEAR(chi2_quantile(10, 0.975), 20.4832, 1e-3);
  EXPECT_NEAR(chi2_quantile(10, 0.025), 3.24697, 1e-4);
  EXPECT_NEAR(chi2_quantile(2, 0.5), 2 * std::log(2.0), 1e-9);  // exponential median
  EXPECT_GT(chi2_quantile(2.5, 0.5), chi2_quantile(2, 0.5));    // fractional dof
  EXPECT_LT(chi2_quantile(2.5, 0.5), chi2_quantile(3, 0.5));
  const ConfidenceInterval iv = chi2_interval(1.0, 10, 0.95);
  EXPECT_NEAR(iv.lo, 10 / 20.4832, 1e-4);
  EXPECT_NEAR(iv.hi, 10 / 3.24697, 1e-3);
  // Every alpha gives at least one degree of freedom even at the largest cluster.
  for (NoiseAlpha a : {NoiseAlpha::kWhitePM, NoiseAlpha::kFlickerPM, NoiseAlpha::kWhiteFM, NoiseAlpha::kFlickerFM,
                       NoiseAlpha::kRandomWalkFM})
    EXPECT_GE(edf_overlapping(a, 101, 50), 1.0);
}

TEST(AllanAccumulator, GridIsLogSpacedAndBounded) {
  AllanAccumulator acc(GridConfig{10, 64, 34});
  AllanSums s;
  acc.copy_sums(s);
  ASSERT_GT(s.taus.size(), 100u);
  EXPECT_EQ(s.taus.front().m, 1u);
  for (std::size_t i = 1; i < s.taus.size(); ++i) {
    EXPECT_GT(s.taus[i].m, s.taus[i - 1].m);
    const double ratio = static_cast<double>(s.taus[i].m) / static_cast<double>(s.taus[i - 1].m);
    if (s.taus[i].m > 20) {
      EXPECT_LT(ratio, 1.35) << "grid step at m = " << s.taus[i].m;
    }
    EXPECT_LE(s.taus[i].m_level, 64u);
    if (s.taus[i].level > 0) {
      EXPECT_GT(s.taus[i].m_level, 32u);
    }
  }
  // State does not depend on the record length: ~34 levels x 129 x 6 doubles.
  EXPECT_LT(acc.memory_bytes(), 1u << 20);
}

TEST(AllanAccumulator, GridOutsideItsRangesIsRefusedByName) {
  EXPECT_TRUE(check_grid(GridConfig{}));
  EXPECT_TRUE(check_grid(GridConfig{1000, 1 << 20, 40}));
  const Status ppd = check_grid(GridConfig{0, 64, 34});
  ASSERT_FALSE(ppd);
  EXPECT_EQ(ppd.error().message, "allan: points_per_decade 0 out of range, expected 1..1000");
  const Status m0 = check_grid(GridConfig{10, 3, 34});
  ASSERT_FALSE(m0);
  EXPECT_NE(m0.error().message.find("m0 3"), std::string::npos) << m0.error().message;
  const Status levels = check_grid(GridConfig{10, 64, 41});
  ASSERT_FALSE(levels);
  EXPECT_NE(levels.error().message.find("max_levels 41"), std::string::npos) << levels.error().message;
  // analyze_file takes its grid from a caller: refused before anything is read.
  AnalysisConfig bad;
  bad.grid.points_per_decade = 0;
  readers::ReadOptions in;
  in.acc_path = "/nonexistent/imurt-allan-input";
  const auto analysed = analyze_file(in, std::nullopt, bad);
  ASSERT_FALSE(analysed);
  EXPECT_NE(analysed.error().message.find("points_per_decade 0"), std::string::npos) << analysed.error().message;
  // A bad grid is a programming error: asserted in debug builds, clamped into range in release builds.
  EXPECT_DEBUG_DEATH(
      {
        const AllanAccumulator acc(GridConfig{0, 64, 34});
        EXPECT_EQ(acc.config().points_per_decade, 1);
        EXPECT_GT(acc.grid_size(), 0u);
      },
      "check_grid");
}

TEST(AllanAccumulator, BoundedMemoryWithinExactConfidenceInterval) {
  const double rate = 100, dt = 1 / rate;
  NoiseGen gen(7, dt, test::ig1_truth());
  const std::size_t n = 300'000;
  std::vector<AxisArray> y(n);
  AllanAccumulator acc;
  for (auto& v : y) {
    v = gen.next();
    acc.add(v);
  }
  AllanSums sums;
  acc.copy_sums(sums);
  const AllanCurve stream = make_curve(sums, dt, 0.1);
  std::vector<std::uint64_t> ms;
  for (const AllanPoint& p : stream.points) ms.push_back(p.m);
  const AllanCurve exact = exact_curve(y, dt, ms);
  ASSERT_EQ(exact.points.size(), stream.points.size());
  int cascade_points = 0;
  for (std::size_t i = 0; i < exact.points.size(); ++i) {
    const AllanPoint& e = exact.points[i];
    const AllanPoint& s = stream.points[i];
    ASSERT_EQ(e.m, s.m);
    for (int a = 0; a < kAxes; ++a) {
      if (s.level == 0) {
        EXPECT_NEAR(s.avar[a] / e.avar[a], 1.0, 1e-9) << "level 0 is exact, m = " << s.m << " axis " << a;
      } else {
        EXPECT_GE(s.avar[a], e.lo[a]) << "m = " << s.m << " axis " << a;
        EXPECT_LE(s.avar[a], e.hi[a]) << "m = " << s.m << " axis " << a;
        // And much closer than the interval: same terms, every 2^L-th kept.
        EXPECT_LT(std::abs(std::log(s.avar[a] / e.avar[a])), 0.5 * std::log(e.hi[a] / e.lo[a]));
      }
    }
    if (s.level > 0) ++cascade_points;
  }
  EXPECT_GE(cascade_points, 10);
}

// IG1 gyro and acc figures, 1 h at 50 Hz, 20 seeds: N within 2% on every axis; K determinable and inside its
// reported 95% interval in >= 90% of the seeded runs (counted per axis and per run).
TEST(AllanFit, Ig1WhiteAndRandomWalkTwentySeeds) {
  const auto truth = test::ig1_truth();
  int k_in = 0, k_total = 0, runs_all_in = 0;
  double worst_n = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const AllanResult r = run(seed, 50, 3600, truth);
    bool all_in = true;
    for (int a = 0; a < kAxes; ++a) {
      const ParamEstimate& n = r.fits[a].p[kTermN];
      ASSERT_TRUE(n.determinable) << "seed " << seed << " axis " << a;
      worst_n = std::max(worst_n, std::abs(n.value / truth[a].N - 1));
      EXPECT_NEAR(n.value / truth[a].N, 1.0, 0.02) << "seed " << seed << " axis " << a;
      EXPECT_LE(n.lo, n.value);
      EXPECT_GE(n.hi, n.value);
      const ParamEstimate& k = r.fits[a].p[kTermK];
      // Not determinable counts as a miss (the acc crossover sits at ~80 s, close to a 1 h record's reach).
      const bool in = k.determinable && k.lo <= truth[a].K && truth[a].K <= k.hi;
      k_in += in;
      all_in = all_in && in;
      ++k_total;
      EXPECT_FALSE(r.fits[a].p[kTermR].determinable && r.fits[a].p[kTermR].value > 10 * truth[a].K)
          << "spurious rate ramp dominates, seed " << seed << " axis " << a;
    }
    runs_all_in += all_in;
  }
  std::printf("N worst relative error %.4f; K inside its 95%% interval: %d / %d axis-runs\n", worst_n, k_in, k_total);
  EXPECT_GE(k_in, static_cast<int>(0.9 * k_total));
}

// Twenty seeded runs from `first_seed`: N within 2% on every axis, and `term`'s 95% interval holds the truth
// (`value`) in >= 90% of the axis-runs.
void expect_interval_holds_twenty_seeds(std::uint64_t first_seed, double rate, double seconds,
                                        const std::array<AxisTruth, kAxes>& truth, Term term, double AxisTruth::*value,
                                        const char* name) {
  int in = 0, total = 0;
  for (std::uint64_t seed = first_seed; seed < first_seed + 20; ++seed) {
    const AllanResult r = run(seed, rate, seconds, truth);
    for (int a = 0; a < kAxes; ++a) {
      EXPECT_NEAR(r.fits[a].p[kTermN].value / truth[a].N, 1.0, 0.02) << "seed " << seed << " axis " << a;
      const ParamEstimate& e = r.fits[a].p[term];
      ASSERT_TRUE(e.determinable) << "seed " << seed << " axis " << a << ": " << e.note;
      in += e.lo <= truth[a].*value && truth[a].*value <= e.hi;
      ++total;
    }
  }
  std::printf("%s inside its 95%% interval: %d / %d axis-runs\n", name, in, total);
  EXPECT_GE(in, static_cast<int>(0.9 * total));
}

// Bias instability (flicker) on top of the IG1 noise: B inside its 95% interval in >= 90% of 20 seeded runs.
TEST(AllanFit, BiasInstabilityTwentySeeds) {
  auto truth = test::ig1_truth();
  for (int a = 0; a < 3; ++a) truth[a].B = 1.5e-4;  // rad/s: plateau 1e-4 from ~6 s to ~300 s
  for (int a = 3; a < 6; ++a) truth[a].B = 6e-3;    // m/s^2: plateau 4e-3 from ~5 s
  expect_interval_holds_twenty_seeds(100, 25, 2400, truth, kTermB, &AxisTruth::B, "B");
}

// Angle/velocity quantisation: Q found at short tau, N still within 2%.
TEST(AllanFit, QuantisationTwentySeeds) {
  auto truth = test::ig1_truth();
  for (int a = 0; a < 3; ++a) truth[a].Q = 2.5e-5;  // rad: 3Q^2/tau^2 above N^2/tau below ~0.03 s
  for (int a = 3; a < 6; ++a) truth[a].Q = 1e-3;    // m/s
  expect_interval_holds_twenty_seeds(200, 100, 1200, truth, kTermQ, &AxisTruth::Q, "Q");
}

TEST(AllanFit, TooShortRecordSaysKNotDeterminable) {
  const AllanResult r = run(5, 100, 60, test::ig1_truth());
  for (int a = 0; a < kAxes; ++a) {
    const ParamEstimate& k = r.fits[a].p[kTermK];
    EXPECT_FALSE(k.determinable) << "axis " << a;
    EXPECT_NE(k.note.find("K not determinable"), std::string::npos) << k.note;
    EXPECT_GT(k.upper, 0);
    EXPECT_NEAR(r.fits[a].p[kTermN].value / test::ig1_truth()[a].N, 1.0, 0.05);
  }
  EXPECT_FALSE(r.combined[0][kTermK].determinable);
  EXPECT_NE(summary_text(r).find("K not determinable"), std::string::npos);
}

class AllanOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("imurt_allan_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  std::filesystem::path dir_;
};

// Rules 7 and 8 on a file: a still record passes the motion check, a 3 s turn is found where it is; times printed to
// 20 ms (every other one repeats) are accepted, counted, and the rate is still 100 Hz.
TEST_F(AllanOutput, MotionIsDetectedAndRepeatedTimesAreAccepted) {
  const auto write = [&](const char* name, double turn_rad_s, Nanoseconds print_ns) {
    NoiseGen gen(3, 0.01, test::ig1_truth());
    std::ofstream f(path(name));
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    for (int i = 0; i < 6000; ++i) {
      const AxisArray y = gen.next();
      const Nanoseconds t = static_cast<Nanoseconds>(i) * 10'000'000;
      const bool turning = t >= 5'000'000'000 && t < 8'000'000'000;
      f << (t / print_ns) * print_ns << "," << y[0] + (turning ? turn_rad_s : 0.0) << "," << y[1] << "," << y[2] << ","
        << y[3] << "," << y[4] << "," << y[5] + 9.81 << "\n";
    }
  };
  readers::ReadOptions in;
  in.format = readers::InputFormat::kEuroc;
  write("still.csv", 0, 1);
  in.acc_path = path("still.csv");
  auto r = analyze_file(in, std::nullopt, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->motion.checked);
  EXPECT_EQ(r->motion.windows, 60u);
  EXPECT_EQ(r->motion.moving, 0u) << r->motion.what;
  EXPECT_EQ(r->time_repeats, 0u);
  write("turned.csv", 0.1, 1);
  in.acc_path = path("turned.csv");
  r = analyze_file(in, std::nullopt, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->motion.moving, 3u) << r->motion.what;
  EXPECT_EQ(r->motion.first_s, 5.0);
  EXPECT_EQ(r->motion.last_s, 7.0);
  EXPECT_NE(r->motion.what.find("gyr_x 5.7"), std::string::npos) << r->motion.what;
  write("repeats.csv", 0, 20'000'000);
  in.acc_path = path("repeats.csv");
  r = analyze_file(in, std::nullopt, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->time_repeats, 3000u);
  EXPECT_EQ(r->gaps, 0u);
  EXPECT_NEAR(1.0 / r->dt, 100.0, 1e-9);
  ASSERT_TRUE(write_result_yaml(path("allan.yaml"), *r));
  const std::string text = slurp(path("allan.yaml"));
  EXPECT_NE(text.find("time_repeats: 3000"), std::string::npos) << text;
  EXPECT_NE(text.find("motion: \"none (60 windows of 1 s)\""), std::string::npos) << text;
}

TEST_F(AllanOutput, FilesCarryUnitsIntervalsAndKeys) {
  const AllanResult r = run(11, 100, 1800, test::ig1_truth());
  for (const Status& s : {write_result_yaml(path("allan.yaml"), r), write_kalibr_yaml(path("imu.yaml"), r, "/imu0"),
                          write_imu_utils_yaml(path("imu_utils.yaml"), r, "ig1"), write_curve_csv(path("allan.csv"), r),
                          write_svg_plot(path("allan.svg"), r)})
    ASSERT_TRUE(s) << s.error().message;

  const YAML::Node res = YAML::LoadFile(path("allan.yaml"));
  EXPECT_EQ(res["gyroscope"]["rate_unit"].as<std::string>(), "rad/s");
  EXPECT_EQ(res["gyroscope"]["x"]["N"]["unit"].as<std::string>(), "rad/s/sqrt(Hz)");
  EXPECT_EQ(res["accelerometer"]["combined"]["K"]["unit"].as<std::string>(), "m/s^2/s/sqrt(Hz)");
  const double n = res["gyroscope"]["x"]["N"]["value"].as<double>();
  EXPECT_NEAR(res["gyroscope"]["x"]["N"]["discrete_sigma"].as<double>(), n * std::sqrt(100.0), 1e-6 * n * 10);
  EXPECT_LT(res["gyroscope"]["x"]["N"]["lower"].as<double>(), n);
  EXPECT_GT(res["gyroscope"]["x"]["N"]["upper"].as<double>(), n);
  const double k = res["gyroscope"]["combined"]["K"]["value"].as<double>();
  EXPECT_NEAR(res["gyroscope"]["combined"]["K"]["discrete_sigma"].as<double>(), k * std::sqrt(0.01), 1e-6 * k);

  const YAML::Node kal = YAML::LoadFile(path("imu.yaml"));
  for (const char* key : {"accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
                          "gyroscope_random_walk", "update_rate"})
    EXPECT_GT(kal[key].as<double>(), 0) << key;
  EXPECT_EQ(kal["rostopic"].as<std::string>(), "/imu0");
  EXPECT_NEAR(kal["gyroscope_noise_density"].as<double>(), 2.35e-4, 2.35e-4 * 0.03);
  EXPECT_NE(slurp(path("imu.yaml")).find("# "), std::string::npos);

  const std::string iu = slurp(path("imu_utils.yaml"));
  EXPECT_EQ(iu.rfind("%YAML:1.0\n", 0), 0u);
  for (const char* key : {"type: IMU", "name: ig1", "Gyr:", "Acc:", "unit:", "avg-axis:", "x-axis:", "y-axis:",
                          "z-axis:", "gyr_n:", "gyr_w:", "acc_n:", "acc_w:"})
    EXPECT_NE(iu.find(key), std::string::npos) << key;

  std::ifstream csv(path("allan.csv"));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("tau_s,gyr_x_adev,gyr_x_lower,gyr_x_upper,gyr_x_clusters", 0), 0u) << header;
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, r.curve.points.size());

  const std::string svg = slurp(path("allan.svg"));
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("<polygon"), std::string::npos);                  // confidence band
  EXPECT_NE(svg.find("stroke-dasharray=\"6,4\""), std::string::npos);  // fitted model
  EXPECT_NE(svg.find("Accelerometer"), std::string::npos);

  const Status bad = write_result_yaml((dir_ / "no/such/dir/x.yaml").string(), r);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("no/such/dir/x.yaml: cannot open for writing"), std::string::npos)
      << bad.error().message;
  EXPECT_EQ(bad.error().code, ENOENT);
}

}  // namespace
}  // namespace imurt::allan
