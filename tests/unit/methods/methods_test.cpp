// Calibration methods on exact synthetic data: parameter recovery, identity property, failure explanations.
#include <gtest/gtest.h>

#include "imurt/methods/multi_pose.hpp"
#include "imurt/methods/six_face.hpp"
#include "imurt/methods/static_detector.hpp"
#include "imurt/methods/static_plot.hpp"
#include "synth.hpp"

namespace m = imurt::methods;

namespace {

void expect_model_near(const imurt::corrector::TriadModel& got, const imurt::corrector::TriadModel& want, double tol_T,
                       double tol_K_rel, double tol_b) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got.T(r, c), want.T(r, c), tol_T) << "T(" << r << "," << c << ")";
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(got.K(j) / want.K(j), 1.0, tol_K_rel) << "K(" << j << ")";
    EXPECT_NEAR(got.b(j), want.b(j), tol_b) << "b(" << j << ")";
  }
}

// ---------- static detector ----------

TEST(StaticDetector, VarianceMatchesDefinition) {
  std::vector<Eigen::Vector3d> v{{1, 2, 3}, {2, 2, 5}, {3, 2, 7}};
  const Eigen::Vector3d var = m::interval_variance(v, {0, 2});
  EXPECT_DOUBLE_EQ(var(0), 1.0);  // unbiased: sum sq dev 2 / (3 - 1)
  EXPECT_DOUBLE_EQ(var(1), 0.0);
  EXPECT_DOUBLE_EQ(var(2), 4.0);
}

TEST(StaticDetector, FindsRunsBelowThreshold) {
  std::vector<double> s{INFINITY, 1, 1, 5, 5, 1, 1, 1, INFINITY};
  const auto ivs = m::detect_static(s, 2.0);
  ASSERT_EQ(ivs.size(), 2u);
  EXPECT_EQ(ivs[0].start, 1u);
  EXPECT_EQ(ivs[0].end, 2u);
  EXPECT_EQ(ivs[1].start, 5u);
  EXPECT_EQ(ivs[1].end, 7u);
  EXPECT_EQ(m::keep_long(ivs, 3).size(), 1u);
}

TEST(StaticDetector, WindowIsOddAndEdgesNeverStatic) {
  std::vector<Eigen::Vector3d> v(300, Eigen::Vector3d::Ones());
  const auto s = m::window_variance_norm(v, 100);  // forced to 101
  ASSERT_EQ(s.size(), 300u);
  EXPECT_TRUE(std::isinf(s[49]));
  EXPECT_EQ(s[50], 0.0);
  EXPECT_EQ(s[249], 0.0);
  EXPECT_TRUE(std::isinf(s[250]));
  EXPECT_TRUE(m::window_variance_norm(std::vector<Eigen::Vector3d>(50), 101).empty());
}

TEST(StaticDetector, InitialIntervalByTime) {
  std::vector<double> t;
  for (int i = 0; i < 1000; ++i) t.push_back(i * 0.01);
  const auto iv = m::initial_interval(t, 5.0);
  EXPECT_EQ(iv.start, 0u);
  EXPECT_EQ(iv.end, 499u);
}

// ---------- six-position ----------

TEST(SixFace, ExactDataRecoversParameters) {
  const synth::Truth tr = synth::default_truth();
  const auto rec = synth::six_face(tr);
  m::SixFaceOptions o;
  o.gravity = tr.g;
  const auto r = m::calibrate_six_face(rec.acc, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  EXPECT_EQ(r.segments.size(), 6u);
  // Upper-triangular truth is a special case of the full unit-diagonal T of the six-position method.
  expect_model_near(r.model, tr.acc, 1e-9, 1e-9, 1e-6);
  EXPECT_LT(r.residuals.rms, 1e-6);
}

TEST(SixFace, IdentityModelGivesIdentity) {
  synth::Truth tr = synth::default_truth();
  tr.acc = imurt::corrector::TriadModel{};
  const auto rec = synth::six_face(tr);
  const auto r = m::calibrate_six_face(rec.acc, {});
  ASSERT_TRUE(r.status) << r.status.error().message;
  expect_model_near(r.model, imurt::corrector::TriadModel{}, 1e-12, 1e-12, 1e-12);
}

TEST(SixFace, LinearFitWithNoiseGivesHonestStd) {
  synth::Truth tr = synth::default_truth();
  tr.acc_noise = 3.0;  // counts
  const auto rec = synth::six_face(tr, 20);
  const auto r = m::calibrate_six_face(rec.acc, {});
  ASSERT_TRUE(r.status) << r.status.error().message;
  for (int j = 0; j < 3; ++j) {
    EXPECT_GT(r.std.K(j), 0);
    EXPECT_LT(std::abs(r.model.K(j) - tr.acc.K(j)), 5 * r.std.K(j));
    EXPECT_LT(std::abs(r.model.b(j) - tr.acc.b(j)), 5 * r.std.b(j));
  }
}

TEST(SixFace, MissingFaceIsExplained) {
  const synth::Truth tr = synth::default_truth();
  synth::Builder b(tr);
  b.hold(5);
  b.move_to(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitZ()).toRotationMatrix(),
            2);
  b.hold(5);
  const auto r = m::calibrate_six_face(b.take().acc, {});
  EXPECT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("missing"), std::string::npos) << r.status.error().message;
  EXPECT_NE(r.status.error().message.find("-z"), std::string::npos) << r.status.error().message;
}

TEST(SixFace, DegenerateSegmentsAreRejectedNotNaN) {
  std::vector<Eigen::Vector3d> raw(600, Eigen::Vector3d(1, 2, 3));
  std::vector<m::KnownSegment> segs{{{0, 99}, {0, 0, 9.8}, "+z"}, {{100, 199}, {0, 0, 9.8}, "+z"}};
  const auto r = m::fit_linear_triad(raw, segs);
  EXPECT_FALSE(r.status);
  EXPECT_FALSE(r.status.error().message.empty());
}

TEST(ModelFromM, RoundTrip) {
  const auto tr = synth::default_truth();
  const Eigen::Matrix3d M = (tr.gyr.T * tr.gyr.K.asDiagonal()).inverse();
  const auto mdl = m::model_from_m(M, tr.gyr.b);
  ASSERT_TRUE(mdl.has_value());
  expect_model_near(*mdl, tr.gyr, 1e-15, 1e-14, 0);
  EXPECT_FALSE(m::model_from_m(Eigen::Matrix3d::Zero(), tr.gyr.b).has_value());
}

// ---------- rate table ----------

TEST(RateTable, ExactDataRecoversParameters) {
  const auto tr = synth::default_truth();
  const double rate = 1.5;
  std::vector<Eigen::Vector3d> raw;
  auto push = [&](const Eigen::Vector3d& w, int n) {
    for (int i = 0; i < n; ++i) raw.push_back(tr.gyr.invert(w));
  };
  push(Eigen::Vector3d::Zero(), 300);
  for (int axis = 0; axis < 3; ++axis)
    for (double sense : {1.0, -1.0}) {
      for (int i = 1; i <= 50; ++i) push(Eigen::Vector3d::Unit(axis) * sense * rate * i / 50.0, 1);  // ramp
      push(Eigen::Vector3d::Unit(axis) * sense * rate, 400);
      for (int i = 49; i >= 0; --i) push(Eigen::Vector3d::Unit(axis) * sense * rate * i / 50.0, 1);
      push(Eigen::Vector3d::Zero(), 200);
    }
  m::RateTableOptions o;
  o.rates = Eigen::Vector3d::Constant(rate);
  const auto r = m::calibrate_rate_table(raw, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  expect_model_near(r.model, tr.gyr, 1e-9, 1e-9, 1e-6);
}

// ---------- multi-pose ----------

TEST(MultiPose, EllipsoidGuessIsExactOnExactMeans) {
  const auto tr = synth::default_truth();
  std::vector<Eigen::Vector3d> means;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  for (int i = 0; i < 15; ++i) {
    const Eigen::Vector3d u = Eigen::Vector3d(nd(rng), nd(rng), nd(rng)).normalized();
    means.push_back(tr.acc.invert(u * tr.g));
  }
  const auto g = m::ellipsoid_initial_guess(means, tr.g);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  expect_model_near(*g, tr.acc, 1e-8, 1e-8, 1e-4);
}

TEST(MultiPose, Rk4MatchesClosedFormRotation) {
  // Fixed axis, rate linear between samples: the exact rotation is exp(axis * trapezoid integral).
  std::vector<double> t;
  std::vector<Eigen::Vector3d> w;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  double angle = 0;
  for (int i = 0; i <= 150; ++i) {
    t.push_back(i * 0.01);
    w.push_back(axis * 2.0 * std::sin(M_PI * i / 150.0));
    if (i > 0) angle += 0.5 * (w[i].norm() + w[i - 1].norm()) * 0.01;
  }
  const Eigen::Matrix3d R = m::integrate_rotation(t, w, 0, 150);
  const Eigen::Matrix3d want = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  EXPECT_LT((R - want).norm(), 1e-9);
}

TEST(MultiPose, ExactDataRecoversParametersDefaultMode) {
  const auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 24);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  EXPECT_EQ(r.intervals.size(), 25u);
  expect_model_near(r.acc.model, tr.acc, 1e-9, 1e-9, 1e-5);
  // Gyro: RK4 on 100 Hz samples limits the recovery (the integrated rotations are exact to ~1e-10 per move).
  expect_model_near(r.gyr.model, tr.gyr, 1e-7, 1e-7, 1e-6);
  EXPECT_TRUE(r.acc.rejected.empty());
  EXPECT_TRUE(r.gyr.rejected.empty());
}

TEST(MultiPose, ExactDataRecoversParametersReferenceMode) {
  const auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 24);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.reference_mode = true;
  o.init_static_s = 30;
  o.acc_guess.b = Eigen::Vector3d::Constant(32768);
  o.gyr_guess.K = Eigen::Vector3d::Constant(1.0 / 6258.0);
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  expect_model_near(r.acc.model, tr.acc, 1e-9, 1e-9, 1e-5);
  expect_model_near(r.gyr.model, tr.gyr, 1e-7, 1e-7, 1e-6);
}

// Rule 8: times printed coarser than the period repeat; imu_tk takes them as they are (a step of 0, then one of
// two periods) and so does the default mode, with a warning. Only a step back is refused (BadInputIsRejected).
TEST(MultiPose, RepeatedTimesAreAcceptedAsImuTkTakesThem) {
  const auto tr = synth::default_truth();
  auto rec = synth::multi_pose(tr, 24);
  for (double& t : rec.t) t = 0.02 * std::floor(t / 0.02 + 1e-9);  // 100 Hz printed to 20 ms
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  EXPECT_GT(r.time_repeats, rec.t.size() / 3);
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("timestamps repeat the previous one") != std::string::npos;
  EXPECT_TRUE(warned) << m::format_report(r, o);
  expect_model_near(r.acc.model, tr.acc, 1e-9, 1e-9, 1e-5);  // the acc uses no time
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(r.gyr.model.K(j) / tr.gyr.K(j), 1.0, 5e-3) << j;
}

// Rule 7: a solver stopped by its iteration limit did not find the minimum: the default mode fails, the reference
// mode (imu_tk takes it) keeps the result but marks it untrusted.
TEST(MultiPose, ASolverThatDidNotConvergeFailsOrIsMarkedUntrusted) {
  const auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 24);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.max_iterations = 1;
  auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("did not converge"), std::string::npos) << r.status.error().message;
  o.reference_mode = true;
  o.init_static_s = 30;
  o.acc_guess.b = Eigen::Vector3d::Constant(32768);
  o.gyr_guess.K = Eigen::Vector3d::Constant(1.0 / 6258.0);
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  EXPECT_NE(r.untrusted.find("did not converge in 1 iterations"), std::string::npos) << r.untrusted;
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("not to be trusted") != std::string::npos;
  EXPECT_TRUE(warned);
}

// Rule 7: residuals far above the white noise are a model that does not fit (here the gyro's scale changes by 20 %
// half way): the default mode fails; on the same data unchanged the ratio is about 1.
TEST(MultiPose, ResidualsFarAboveTheNoiseFailNamingTheRatio) {
  synth::Truth tr = synth::default_truth();
  tr.acc_noise = 2.0;
  tr.gyr_noise = 1.0;
  auto rec = synth::multi_pose(tr, 30);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  std::vector<std::string> stages;
  o.progress = [&stages](const std::string& s) { stages.push_back(s); };
  auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  EXPECT_GT(r.acc.noise_ratio, 0.5);
  EXPECT_LT(r.acc.noise_ratio, 3.0);
  EXPECT_GT(r.gyr.noise_ratio, 0.5);
  EXPECT_LT(r.gyr.noise_ratio, 3.0);
  // The progress callback names each stage (the CLI's terminal line).
  ASSERT_FALSE(stages.empty());
  EXPECT_EQ(stages.front().rfind("accelerometer: threshold k = 2 (2..", 0), 0u) << stages.front();
  EXPECT_EQ(stages.back(), "gyroscope");
  const double t_half = rec.t[rec.t.size() / 2];
  const Eigen::Vector3d b = tr.gyr.b;
  for (std::size_t i = 0; i < rec.t.size(); ++i)
    if (rec.t[i] > t_half) rec.gyr[i] = b + 1.2 * (rec.gyr[i] - b);
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("gyroscope residuals are"), std::string::npos) << r.status.error().message;
  EXPECT_NE(r.status.error().message.find("times the sensor's white noise"), std::string::npos);
}

TEST(MultiPose, IdentityModelGivesIdentity) {
  synth::Truth tr;  // identity T, K, b
  const auto rec = synth::multi_pose(tr, 20);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  expect_model_near(r.acc.model, imurt::corrector::TriadModel{}, 1e-9, 1e-9, 1e-9);
  expect_model_near(r.gyr.model, imurt::corrector::TriadModel{}, 1e-7, 1e-7, 1e-12);
}

TEST(MultiPose, RejectsABadPoseAndSaysSo) {
  synth::Truth tr = synth::default_truth();
  tr.acc_noise = 2.0;
  tr.gyr_noise = 1.0;
  auto rec = synth::multi_pose(tr, 30, 11);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  auto clean = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(clean.status) << clean.status.error().message;
  // Disturb one pose: a constant offset of 40 counts (~0.1 m/s^2) over the whole of pose 10 (someone leaning on it).
  const auto iv = clean.intervals[10];
  for (std::size_t i = iv.start; i <= iv.end; ++i) rec.acc[i] += Eigen::Vector3d(40, -30, 25);
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  ASSERT_FALSE(r.acc.rejected.empty()) << m::format_report(r, o);
  EXPECT_EQ(r.acc.rejected[0], 10u);
  bool warned = false;
  for (const auto& w : r.warnings) warned |= w.find("rejected") != std::string::npos;
  EXPECT_TRUE(warned);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(r.acc.model.K(j) / tr.acc.K(j), 1.0, 1e-3);
}

TEST(MultiPose, TooFewIntervalsIsExplainedPerThreshold) {
  const auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 6);
  m::MultiPoseOptions o;
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("k=2"), std::string::npos) << r.status.error().message;
  EXPECT_NE(r.status.error().message.find("k=10"), std::string::npos) << r.status.error().message;
  EXPECT_NE(r.status.error().message.find("7 of >= 100 samples"), std::string::npos) << r.status.error().message;
  EXPECT_EQ(r.trials.size(), 9u);
  EXPECT_FALSE(r.acc.solved);
  EXPECT_TRUE(r.acc.model.K.allFinite());
}

TEST(MultiPose, NoStaticStartIsExplained) {
  const auto tr = synth::default_truth();
  auto rec = synth::multi_pose(tr, 20, 7, 0.0);
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, {});
  ASSERT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("static period"), std::string::npos) << r.status.error().message;
}

TEST(MultiPose, SimilarPosesAreReportedAndUnobservableFails) {
  // All poses tilted a little about +z up: the x/y down directions are never seen.
  const auto tr = synth::default_truth();
  synth::Builder b(tr, 2);
  b.hold(30);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ud(-0.05, 0.05);
  for (int p = 0; p < 20; ++p) {
    b.move_to(
        (Eigen::AngleAxisd(ud(rng), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ud(rng), Eigen::Vector3d::UnitY()))
            .toRotationMatrix(),
        1.0);
    b.hold(3);
  }
  const auto rec = b.take();
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, {});
  ASSERT_FALSE(r.status);
  EXPECT_FALSE(r.status.error().message.empty());
  EXPECT_EQ(r.status.error().message.find("nan"), std::string::npos);
}

TEST(MultiPose, BadInputIsRejected) {
  // Only a step back is refused (a repeated time is accepted: rule 8, MultiPose.RepeatedTimesAreAccepted...).
  std::vector<double> t{0, 1, 0.5};
  std::vector<Eigen::Vector3d> v(3, Eigen::Vector3d::Zero());
  auto r = m::calibrate_multi_pose(t, v, v, {});
  EXPECT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("time goes backwards: sample 2 at t = 0.5 s follows t = 1 s"),
            std::string::npos)
      << r.status.error().message;
  v[1](0) = NAN;
  r = m::calibrate_multi_pose({0, 1, 2}, v, v, {});
  EXPECT_NE(r.status.error().message.find("non-finite"), std::string::npos) << r.status.error().message;
}

// ---------- multi-pose: drifting accelerometer bias ----------

// b(t) = b + rate t is piecewise linear for any knots: the drift model recovers it exactly, the constant model
// cannot (the control), and the reported b is the mean of b(t) over the poses' still samples.
TEST(MultiPoseDrift, LinearDriftIsRecoveredExactly) {
  auto tr = synth::default_truth();
  tr.acc_bias_rate << 0.02, -0.015, 0.01;  // counts/s: ~0.014 m/s^2 on x over the 320 s record
  const auto rec = synth::multi_pose(tr, 64, 7, 30, 3, 1.5);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.acc_bias_knot_s = 60;
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  ASSERT_TRUE(r.acc_bias.modelled) << r.acc_bias.how;
  EXPECT_EQ(r.acc_bias.knot_t_s.size(), 6u);  // 320 s / 60 s -> 5 intervals
  // Mean of b(t) over the still samples of the intervals used.
  double tm = 0, n = 0;
  for (const auto& iv : r.intervals)
    for (std::size_t j = iv.start; j <= iv.end; ++j) {
      tm += rec.t[j];
      n += 1;
    }
  imurt::corrector::TriadModel want = tr.acc;
  want.b = tr.acc.b + tr.acc_bias_rate * (tm / n);
  expect_model_near(r.acc.model, want, 1e-9, 1e-9, 1e-5);
  for (std::size_t k = 0; k < r.acc_bias.knot_t_s.size(); ++k)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(r.acc_bias.knot_b[k](j), tr.acc.b(j) + tr.acc_bias_rate(j) * r.acc_bias.knot_t_s[k], 1e-5);
  const Eigen::Vector3d b_end = tr.acc.b + tr.acc_bias_rate * rec.t.back();
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(r.acc_bias.max_abs_drift(j),
                std::max(std::abs(b_end(j) - want.b(j)), std::abs(tr.acc.b(j) - want.b(j))), 1e-5);
    EXPECT_NEAR(r.acc_bias.drift_at(rec.t.back(), r.acc.model.b)(j), b_end(j) - want.b(j), 1e-5);
  }
  EXPECT_TRUE(std::isfinite(r.acc.std.K(0)));
  // The gyro uses gravity directions with b(t): still exact.
  expect_model_near(r.gyr.model, tr.gyr, 1e-7, 1e-7, 1e-6);
  EXPECT_NE(m::format_report(r, o).find("max |b(t) - b|"), std::string::npos);

  o.acc_bias_knot_s = 0;  // control: a constant bias cannot follow the ramp
  const auto c = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(c.status) << c.status.error().message;
  EXPECT_FALSE(c.acc_bias.modelled);
  double worst = 0;
  for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(c.acc.model.K(j) / tr.acc.K(j) - 1.0));
  EXPECT_GT(worst, 1e-5);
}

TEST(MultiPoseDrift, TooFewPosesPerKnotIntervalFallsBackAndSaysSo) {
  auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 30, 7, 30, 3, 1.5);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.acc_bias_knot_s = 10;  // ~2 poses per interval
  const auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  EXPECT_FALSE(r.acc_bias.modelled);
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("knot interval") != std::string::npos;
  EXPECT_TRUE(warned) << m::format_report(r, o);
  EXPECT_NE(r.acc_bias.how.find("fell back"), std::string::npos) << r.acc_bias.how;
  expect_model_near(r.acc.model, tr.acc, 1e-9, 1e-9, 1e-5);
}

// The random-walk prior on the knots (acc_bias_rw). On exact (integer) data with a linear drift and knots 60 s
// apart, a weak prior changes nothing (the free fit is exact, see above); a very strong one ties the knots together (a
// constant bias, and the ramp then leaks into K as in the constant fit). Bad values are refused.
TEST(MultiPoseDrift, RandomWalkPriorWeakChangesNothingStrongTiesTheKnots) {
  auto tr = synth::default_truth();
  tr.acc_bias_rate << 0.02, -0.015, 0.01;
  const auto rec = synth::multi_pose(tr, 64, 7, 30, 3, 1.5);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.acc_bias_knot_s = 60;
  o.acc_bias_rw = 1.0;  // a random walk far above this drift's (K 2e-4 would call its 3e-3 m/s^2 per knot 2 sigma)
  auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  ASSERT_TRUE(r.acc_bias.modelled) << r.acc_bias.how;
  EXPECT_NE(r.acc_bias.how.find("random-walk prior"), std::string::npos) << r.acc_bias.how;
  ASSERT_EQ(r.acc_bias.knot_t_s.size(), 6u);
  for (std::size_t k = 0; k < r.acc_bias.knot_t_s.size(); ++k)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(r.acc_bias.knot_b[k](j), tr.acc.b(j) + tr.acc_bias_rate(j) * r.acc_bias.knot_t_s[k], 1e-4);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(r.acc.model.K(j) / tr.acc.K(j), 1.0, 1e-8);
  for (int j = 0; j < 3; ++j)
    for (int c = j + 1; c < 3; ++c) EXPECT_NEAR(r.acc.model.T(j, c), tr.acc.T(j, c), 1e-8);
  expect_model_near(r.gyr.model, tr.gyr, 1e-7, 1e-7, 1e-6);

  o.acc_bias_rw = 1e-12;  // a random walk this small: the knots cannot move
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  ASSERT_TRUE(r.acc_bias.modelled);
  const double ramp = (tr.acc_bias_rate * (rec.t.back() - rec.t.front())).cwiseAbs().maxCoeff();
  EXPECT_LT(r.acc_bias.max_abs_drift.maxCoeff(), 1e-3 * ramp);
  double worst = 0;
  for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(r.acc.model.K(j) / tr.acc.K(j) - 1.0));
  EXPECT_GT(worst, 1e-5);

  for (double bad : {-1e-4, std::nan("")}) {
    o.acc_bias_rw = bad;
    r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
    EXPECT_FALSE(r.status);
    EXPECT_NE(r.status.error().message.find("random walk"), std::string::npos) << r.status.error().message;
  }
  o = m::MultiPoseOptions{};
  o.gravity = tr.g;
  o.reference_mode = true;
  o.acc_bias_rw = 2e-4;
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  EXPECT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("reference mode"), std::string::npos) << r.status.error().message;
}

// With the prior, knots 20 s apart (~4 poses per interval, which the free fit refuses: the control) are fitted on
// noisy data (IG1-like white noise, linear drift), and the errors lie within the reported sigmas.
TEST(MultiPoseDrift, RandomWalkPriorAllowsDenseKnots) {
  auto tr = synth::default_truth();
  tr.acc_bias_rate << 0.02, -0.015, 0.01;
  tr.acc_noise = 38;  // counts per sample: ~0.09 m/s^2 (IG1 at 100 Hz)
  const auto rec = synth::multi_pose(tr, 64, 7, 30, 3, 1.5);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  o.acc_bias_knot_s = 20;
  auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  EXPECT_FALSE(r.acc_bias.modelled) << r.acc_bias.how;
  o.acc_bias_rw = 2e-4;
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message << "\n" << m::format_report(r, o);
  ASSERT_TRUE(r.acc_bias.modelled) << r.acc_bias.how;
  EXPECT_EQ(r.acc_bias.knot_t_s.size(), 17u);  // 320 s / 20 s
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT(std::abs(r.acc.model.K(j) - tr.acc.K(j)), 4 * r.acc.std.K(j)) << "K(" << j << ")";
    for (int c = j + 1; c < 3; ++c)
      EXPECT_LT(std::abs(r.acc.model.T(j, c) - tr.acc.T(j, c)), 4 * r.acc.std.T(j, c)) << "T(" << j << c << ")";
  }
}

TEST(MultiPoseDrift, AutomaticIsConstantForShortRecordsAndRejectsBadValues) {
  auto tr = synth::default_truth();
  const auto rec = synth::multi_pose(tr, 24);
  m::MultiPoseOptions o;
  o.gravity = tr.g;
  auto r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  ASSERT_TRUE(r.status) << r.status.error().message;
  EXPECT_FALSE(r.acc_bias.modelled);
  EXPECT_NE(r.acc_bias.how.find("automatic"), std::string::npos) << r.acc_bias.how;
  o.acc_bias_knot_s = -5;
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  EXPECT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("knot spacing"), std::string::npos) << r.status.error().message;
  o.acc_bias_knot_s = 60;
  o.reference_mode = true;
  r = m::calibrate_multi_pose(rec.t, rec.acc, rec.gyr, o);
  EXPECT_FALSE(r.status);
  EXPECT_NE(r.status.error().message.find("reference mode"), std::string::npos) << r.status.error().message;
}

TEST(StaticPlot, WritesAnSvgWithIntervals) {
  m::StaticPlotInput in;
  for (int i = 0; i < 500; ++i) {
    in.t_s.push_back(i * 0.01);
    in.acc_norm.push_back(9.8 + (i > 200 && i < 300 ? 1.0 : 0.0));
    in.statistic.push_back(i > 200 && i < 300 ? 1.0 : 1e-3);
  }
  in.threshold = 0.01;
  in.intervals = {{0, 190}, {310, 499}};
  const std::string svg = m::static_detection_svg(in);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("2 static intervals"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

}  // namespace
