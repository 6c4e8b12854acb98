// Generator, motion profiles and error model: statistics, exact T/K/b, profile geometry, reproducibility.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "imurt/corrector/model.hpp"
#include "imurt/sim/generator.hpp"

using namespace imurt::sim;

namespace {

SimConfig noiseless(ProfileType type) {
  SimConfig c = default_config();
  c.profile.type = type;
  for (TriadConfig* t : {&c.acc, &c.gyr}) t->noise_density = t->random_walk = 0;
  return c;
}

// A noiseless multi-pose run with the given initial rest and number of poses.
SimConfig noiseless_multi_pose(double initial_static_s, int poses) {
  SimConfig c = noiseless(ProfileType::kMultiPose);
  c.profile.initial_static_s = initial_static_s;
  c.profile.poses = poses;
  return c;
}

// Gravity direction (up axis) of the six faces, in protocol order.
const Eigen::Vector3d kFaceUp[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

// Start time of hold i of a six-face profile (holds and rotations alternate).
double hold_start(const SimConfig& c, int i) {
  return i * (c.profile.face_hold_s + c.profile.rotation_s);
}

imurt::corrector::TriadModel model_of(const TriadConfig& t) {
  imurt::corrector::TriadModel m;
  m.T = t.T;
  m.K = t.K;
  m.b = t.b;
  return m;
}

}  // namespace

TEST(SimGenerator, CorrectorOfRawEqualsTruthWithoutNoise) {
  SimConfig c = noiseless_multi_pose(2, 5);
  const auto acc = model_of(c.acc), gyr = model_of(c.gyr);
  ASSERT_FALSE(acc.T.isIdentity());
  std::uint64_t n = generate(c, 0, [&](const TrueSample& t, const RawSample& r) {
    const Eigen::Vector3d a = acc.apply(r.acc), w = gyr.apply(r.gyr);
    ASSERT_LT((a - t.motion.acc).norm(), 1e-12);
    ASSERT_LT((w - t.motion.gyr).norm(), 1e-12);
  });
  EXPECT_GT(n, 1000u);
}

TEST(SimGenerator, WhiteNoiseStdMatchesDensity) {
  SimConfig c = default_config();
  c.rate_hz = 200;
  c.duration_s = 100;  // 20000 samples: std estimate within ~1%
  c.acc.random_walk = c.gyr.random_walk = 0;
  c.acc.T.setIdentity();
  c.acc.K.setOnes();
  c.gyr.T.setIdentity();
  c.gyr.K.setOnes();
  Eigen::Vector3d sa = Eigen::Vector3d::Zero(), sa2 = sa, sg = sa, sg2 = sa;
  const auto n = static_cast<double>(generate(c, 0, [&](const TrueSample& t, const RawSample& r) {
    const Eigen::Vector3d ea = r.acc - t.motion.acc - c.acc.b, eg = r.gyr - t.motion.gyr - c.gyr.b;
    sa += ea;
    sa2 += ea.cwiseProduct(ea);
    sg += eg;
    sg2 += eg.cwiseProduct(eg);
  }));
  ASSERT_EQ(n, 20000);
  const double exp_a = c.acc.noise_density * std::sqrt(c.rate_hz), exp_g = c.gyr.noise_density * std::sqrt(c.rate_hz);
  for (int i = 0; i < 3; ++i) {
    const double std_a = std::sqrt(sa2(i) / n - (sa(i) / n) * (sa(i) / n));
    const double std_g = std::sqrt(sg2(i) / n - (sg(i) / n) * (sg(i) / n));
    EXPECT_NEAR(std_a / exp_a, 1.0, 0.03) << "acc axis " << i;
    EXPECT_NEAR(std_g / exp_g, 1.0, 0.03) << "gyr axis " << i;
    EXPECT_NEAR(sa(i) / n, 0.0, 4 * exp_a / std::sqrt(n));
  }
}

TEST(SimGenerator, RandomWalkVarianceGrowsLinearly) {
  // The bias walk has independent steps of variance K^2 dt, so an increment over L samples has variance K^2 L dt:
  // check two lags over non-overlapping windows of one long run (white noise off to see the bias alone).
  SimConfig c = default_config();
  c.rate_hz = 100;
  c.duration_s = 1000;
  c.acc.noise_density = 0;
  c.acc.random_walk = 0.01;
  std::vector<double> beta;
  beta.reserve(100000);
  Generator g(c);
  TrueSample t;
  RawSample r;
  while (g.next(t, r)) beta.push_back((g.acc_model().last_bias() - c.acc.b)(0));
  ASSERT_EQ(beta.size(), 100000u);
  auto increment_var = [&](std::size_t lag) {
    double s2 = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k + lag < beta.size(); k += lag, ++n)
      s2 += (beta[k + lag] - beta[k]) * (beta[k + lag] - beta[k]);
    return s2 / static_cast<double>(n);
  };
  const double dt = 0.01, K2 = 0.01 * 0.01;
  EXPECT_NEAR(increment_var(100) / (K2 * 100 * dt), 1.0, 0.15);  // 1000 windows: +-4.5 % (1 sigma)
  EXPECT_NEAR(increment_var(400) / (K2 * 400 * dt), 1.0, 0.3);   // 250 windows: +-9 %
}

TEST(SimGenerator, GaussMarkovIsStationaryWithConfiguredSigma) {
  SimConfig c = default_config();
  c.rate_hz = 100;
  c.duration_s = 200;
  c.gyr.noise_density = c.gyr.random_walk = 0;
  c.gyr.bias_instability = {{1e-3, 0.5}};
  double s = 0, s2 = 0;
  const auto n = static_cast<double>(generate(c, 0, [&](const TrueSample&, const RawSample& r) {
    const double e = r.gyr(1) - c.gyr.b(1);  // static profile: the true rate is 0
    s += e;
    s2 += e * e;
  }));
  const double sigma = kFlickerPlateau * 1e-3 / kGaussMarkovAdevPeak;
  EXPECT_NEAR(std::sqrt(s2 / n - (s / n) * (s / n)) / sigma, 1.0, 0.15);
}

TEST(SimGenerator, SameSeedSameOutputDifferentSeedDifferent) {
  SimConfig c = default_config();
  c.profile.type = ProfileType::kMultiPose;
  c.duration_s = 20;
  auto run = [&](std::uint64_t seed) {
    c.seed = seed;
    std::vector<double> v;
    generate(c, 0, [&](const TrueSample& t, const RawSample& r) {
      v.push_back(r.acc(0));
      v.push_back(r.gyr(2));
      v.push_back(t.motion.q.w());
    });
    return v;
  };
  const auto a = run(7), b = run(7), d = run(8);
  ASSERT_EQ(a.size(), 6000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, d);
  // Reference values pin the sequence across builds (own Box-Muller on mt19937_64, not std::normal_distribution);
  // the tolerance only allows for last-bit differences of libm's log/sin/cos.
  EXPECT_NEAR(a[0], -0.15094160733138495, 1e-12);
  EXPECT_NEAR(a[1], 0.00048829971808162648, 1e-12);
  EXPECT_NEAR(a[3 * 1999], 0.09905729310270478, 1e-12);
  EXPECT_NEAR(a[3 * 1999 + 1], 0.0045723078120793485, 1e-12);
}

// The true motion in the middle of hold i.
TrueMotion mid_hold(const MotionProfile& p, const SimConfig& c, int i) {
  TrueMotion m;
  p.at(hold_start(c, i) + 0.5 * c.profile.face_hold_s, m);
  return m;
}

TEST(SimProfile, SixFaceGivesPlusMinusGOnEachAxis) {
  SimConfig c = noiseless(ProfileType::kSixFace);
  MotionProfile p(c.profile, c.gravity, c.seed);
  ASSERT_NEAR(p.duration(), 6 * c.profile.face_hold_s + 5 * c.profile.rotation_s, 1e-9);
  for (int f = 0; f < 6; ++f) {
    const TrueMotion m = mid_hold(p, c, f);
    EXPECT_EQ(m.pose, f);
    EXPECT_TRUE(m.is_static);
    EXPECT_LT((m.acc - c.gravity * kFaceUp[f]).norm(), 1e-9) << "face " << f << ": " << m.acc.transpose();
    EXPECT_EQ(m.gyr.norm(), 0.0);
  }
}

// face_cycles repeats the sequence: the last face (-z up) rotates back to +x up, poses numbered on.
TEST(SimProfile, SixFaceCyclesRepeatTheSequence) {
  SimConfig c = noiseless(ProfileType::kSixFace);
  c.profile.face_cycles = 3;
  MotionProfile p(c.profile, c.gravity, c.seed);
  ASSERT_NEAR(p.duration(), 18 * c.profile.face_hold_s + 17 * c.profile.rotation_s, 1e-9);
  for (int i = 0; i < 18; ++i) {
    const TrueMotion m = mid_hold(p, c, i);
    EXPECT_EQ(m.pose, i);
    EXPECT_TRUE(m.is_static);
    EXPECT_LT((m.acc - c.gravity * kFaceUp[i % 6]).norm(), 1e-9) << "hold " << i << ": " << m.acc.transpose();
    if (i + 1 < 18) {  // mid-rotation to the next face: moving
      TrueMotion r;
      p.at(hold_start(c, i) + c.profile.face_hold_s + 0.5 * c.profile.rotation_s, r);
      EXPECT_FALSE(r.is_static) << "after hold " << i;
    }
  }
}

namespace {
// Quaternion RK4 integration of the body rate (calibration-notes.md section 3).
Eigen::Quaterniond integrate(const Eigen::Quaterniond& q0, const std::vector<Eigen::Vector3d>& w, double dt) {
  auto deriv = [](const Eigen::Quaterniond& q, const Eigen::Vector3d& om) {
    Eigen::Quaterniond d = q * Eigen::Quaterniond(0, om(0), om(1), om(2));
    d.coeffs() *= 0.5;
    return d;
  };
  Eigen::Quaterniond q = q0;
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const Eigen::Vector3d wm = 0.5 * (w[i] + w[i + 1]);
    auto k1 = deriv(q, w[i]);
    Eigen::Quaterniond q2(q.coeffs() + 0.5 * dt * k1.coeffs());
    auto k2 = deriv(q2, wm);
    Eigen::Quaterniond q3(q.coeffs() + 0.5 * dt * k2.coeffs());
    auto k3 = deriv(q3, wm);
    Eigen::Quaterniond q4(q.coeffs() + dt * k3.coeffs());
    auto k4 = deriv(q4, w[i + 1]);
    q.coeffs() += dt / 6.0 * (k1.coeffs() + 2 * k2.coeffs() + 2 * k3.coeffs() + k4.coeffs());
    q.normalize();
  }
  return q;
}
}  // namespace

TEST(SimProfile, MultiPoseAttitudeIntegratesFromOmega) {
  SimConfig c = noiseless_multi_pose(3, 40);
  c.rate_hz = 200;
  MotionProfile p(c.profile, c.gravity, c.seed);
  // 1 + 2 * poses segments; holds within [hold_min, hold_max], moves within [move_min, move_max].
  ASSERT_EQ(p.segments().size(), 81u);
  // Integrate through each pose-to-pose transition and compare with the true attitude and gravity direction.
  const double dt = 1.0 / c.rate_hz;
  double worst = 0;
  for (std::size_t s = 1; s < p.segments().size(); s += 2) {
    const Segment& move = p.segments()[s];
    EXPECT_EQ(move.kind, Segment::Kind::kMove);
    EXPECT_GE(move.duration, c.profile.move_min_s);
    EXPECT_LE(move.duration, c.profile.move_max_s);
    const double hold = p.segments()[s + 1].duration;
    EXPECT_GE(hold, c.profile.hold_min_s);
    EXPECT_LE(hold, c.profile.hold_max_s);
    const double ta = move.t0 - 0.5, tb = move.t0 + move.duration + 0.5;
    const int n = static_cast<int>(std::round((tb - ta) / dt));
    std::vector<Eigen::Vector3d> w;
    TrueMotion m0, m1, m;
    p.at(ta, m0);
    for (int i = 0; i <= n; ++i) {
      p.at(ta + i * dt, m);
      w.push_back(m.gyr);
    }
    p.at(ta + n * dt, m1);
    EXPECT_TRUE(m0.is_static && m1.is_static);
    const Eigen::Quaterniond q = integrate(m0.q, w, dt);
    worst = std::max(worst, q.angularDistance(m1.q));
    // Residual of the gyro calibration: R^T g_i - g_{i+1} with R the integrated relative rotation.
    const Eigen::Matrix3d R = (m0.q.conjugate() * q).toRotationMatrix();
    EXPECT_LT((R.transpose() * m0.acc - m1.acc).norm(), 1e-4);
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(SimProfile, TurntableRatesKnownAndBothSenses) {
  SimConfig c = noiseless(ProfileType::kTurntable);
  c.profile.turntable_rates = Eigen::Vector3d(1.0, 2.0, 0.5);
  MotionProfile p(c.profile, c.gravity, c.seed);
  int spins = 0;
  for (const Segment& s : p.segments()) {
    if (s.kind != Segment::Kind::kSpin) continue;
    TrueMotion m;
    p.at(s.t0 + 0.5 * s.duration, m);
    const int ax = s.axis.x() != 0 ? 0 : (s.axis.y() != 0 ? 1 : 2);
    EXPECT_NEAR(std::abs(m.gyr(ax)), c.profile.turntable_rates(ax), 1e-12);
    EXPECT_NEAR(m.gyr.norm(), c.profile.turntable_rates(ax), 1e-12);
    EXPECT_NEAR(m.acc(ax), c.gravity, 1e-9);  // spin axis vertical
    EXPECT_FALSE(m.is_static);
    ++spins;
  }
  EXPECT_EQ(spins, 6);
}

TEST(SimWire, SixteenBitQuantisesAndSaturates) {
  WireSettings w;
  w.precision32 = false;
  w.acc_range_g = 2;
  const Eigen::Vector3d a = acc_to_wire(Eigen::Vector3d(1.23456 * imurt::kStandardGravity, 1.5, -100.0), w);
  EXPECT_DOUBLE_EQ(a(0), 1.235);
  EXPECT_NEAR(a(1), 0.153, 1e-12);  // 0.15296 g
  EXPECT_DOUBLE_EQ(a(2), -2.0);
  const Eigen::Vector3d g = gyr_to_wire(Eigen::Vector3d(0.1, 100.0, 0), w, true);
  EXPECT_NEAR(g(0), 5.7, 1e-12);  // 5.7296 deg/s at 0.1 deg/s resolution
  EXPECT_DOUBLE_EQ(g(1), 2000.0);
}

TEST(SimGenerator, FastEnoughForLongRecords) {
  SimConfig c = default_config();
  c.rate_hz = 400;
  c.duration_s = 100;  // 40000 samples
  double sink = 0;
  const auto t0 = imurt::monotonic_now();
  generate(c, 0, [&](const TrueSample&, const RawSample& r) { sink += r.acc(2); });
  const double s = static_cast<double>(imurt::monotonic_now() - t0) * 1e-9;
  EXPECT_GT(sink, 0);
  RecordProperty("ns_per_sample", std::to_string(s / 40000 * 1e9));
  EXPECT_LT(s, 5.0);  // release: ~0.01 s; the bound only catches pathological slowness (sanitizers, debug)
}
