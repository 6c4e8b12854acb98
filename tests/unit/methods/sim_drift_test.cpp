// Accelerometer accuracy of the multi-pose fit on the high-accuracy protocol (docs/calibration.md, "Accuracy"):
// the simulator with the IG1 noise INCLUDING the bias random walk (acc K 1.98e-4 m/s^2/sqrt(s)) over a long record,
// with the drifting-bias model (the automatic default for such a record) against the constant-bias fit (control).
// 100 Hz: the white-noise limit depends on the still time, not on the sample count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "imurt/methods/multi_pose.hpp"
#include "sim_common.hpp"

namespace m = imurt::methods;
namespace sim = imurt::sim;

namespace {

struct Errors {
  double e[6] = {0}, sd[6] = {0};  // a_yz a_zy a_zx, relative scale x y z
  Eigen::Vector3d eb = Eigen::Vector3d::Zero(), sdb = Eigen::Vector3d::Zero();
  double max_abs() const {
    double v = 0;
    for (double x : e) v = std::max(v, std::abs(x));
    return v;
  }
};

Errors errors(const m::MultiPoseResult& r, const simrec::Run& run) {
  Errors x;
  const int ai[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int k = 0; k < 3; ++k) {
    x.e[k] = r.acc.model.T(ai[k][0], ai[k][1]) - run.acc_truth.T(ai[k][0], ai[k][1]);
    x.sd[k] = r.acc.std.T(ai[k][0], ai[k][1]);
    x.e[3 + k] = r.acc.model.K(k) / run.acc_truth.K(k) - 1.0;
    x.sd[3 + k] = r.acc.std.K(k) / run.acc_truth.K(k);
  }
  x.eb = r.acc.model.b - run.acc_bias_seen;
  x.sdb = r.acc.std.b;
  return x;
}

}  // namespace

// The high-accuracy protocol: 50 s still, then POSES random attitudes held HOLD_S each (+-20 %), 1-2 s moves.
constexpr int kPoses = 200;
constexpr double kHoldS = 30;

simrec::Run high_accuracy_record(unsigned seed) {
  sim::SimConfig cfg = sim::default_config();  // IG1 white noise and random walk
  cfg.profile.type = sim::ProfileType::kMultiPose;
  cfg.profile.poses = kPoses;
  cfg.profile.hold_min_s = 0.8 * kHoldS;
  cfg.profile.hold_max_s = 1.2 * kHoldS;
  cfg.rate_hz = 100;
  cfg.seed = seed;
  return simrec::record(cfg);
}

TEST(SimAccDrift, HighAccuracyProtocolDriftModelBeatsConstantBias) {
  double ss_drift = 0, ss_const = 0;
  int n = 0;
  for (unsigned seed : {21u, 22u, 23u}) {
    const auto run = high_accuracy_record(seed);
    m::MultiPoseOptions o;
    o.gravity = 9.80665;
    const auto r = m::calibrate_multi_pose(run.t, run.acc, run.gyr, o);  // automatic bias model
    ASSERT_TRUE(r.status) << r.status.error().message;
    ASSERT_TRUE(r.acc_bias.modelled) << r.acc_bias.how;
    o.acc_bias_knot_s = 0;
    const auto c = m::calibrate_multi_pose(run.t, run.acc, run.gyr, o);
    ASSERT_TRUE(c.status) << c.status.error().message;
    ASSERT_FALSE(c.acc_bias.modelled);
    const Errors d = errors(r, run), k = errors(c, run);
    // The fitted b(t) follows the true bias (b + random walk) at the knots, to the white-noise level of a knot
    // interval's poses; the reported drift is what the walk did over the record.
    // The first and last knots are extrapolated from one interval's poses (the first pose is the long still
    // start): looser.
    double worst_knot = 0, worst_end_knot = 0, true_drift = 0, ss_knot = 0;
    int n_knot = 0;
    const std::size_t nk = r.acc_bias.knot_t_s.size();
    for (std::size_t q = 0; q < nk; ++q) {
      const auto i = static_cast<std::size_t>(std::lower_bound(run.t.begin(), run.t.end(), r.acc_bias.knot_t_s[q]) -
                                              run.t.begin());
      const Eigen::Vector3d bt = run.acc_bias_true[std::min(i, run.t.size() - 1)];
      double& w = q == 0 || q + 1 == nk ? worst_end_knot : worst_knot;
      w = std::max(w, (r.acc_bias.knot_b[q] - bt).cwiseAbs().maxCoeff());
      if (q > 0 && q + 1 < nk) {
        ss_knot += (r.acc_bias.knot_b[q] - bt).squaredNorm();
        n_knot += 3;
      }
      true_drift = std::max(true_drift, (bt - run.acc_bias_seen).cwiseAbs().maxCoeff());
    }
    std::printf(
        "seed %u (%.0f s, %zu knots %.0f s apart): drift model max err %.2e (bias %.2e), constant %.2e "
        "(bias %.2e); fitted drift %.2e m/s^2 (true %.2e), worst knot error %.2e (end knots %.2e)\n",
        seed, run.t.back(), r.acc_bias.knot_t_s.size(), r.acc_bias.knot_spacing_s, d.max_abs(),
        d.eb.cwiseAbs().maxCoeff(), k.max_abs(), k.eb.cwiseAbs().maxCoeff(), r.acc_bias.max_abs_drift.maxCoeff(),
        true_drift, worst_knot, worst_end_knot);
    const double rms_knot = std::sqrt(ss_knot / n_knot);
    std::printf("  interior knots: RMS error %.2e m/s^2\n", rms_knot);
    EXPECT_LT(rms_knot, 3.5e-3);  // ~2e-3: white noise of a knot interval's poses + the walk's curvature
    EXPECT_LT(worst_knot, 1e-2);
    EXPECT_LT(worst_end_knot, 2e-2);
    EXPECT_NEAR(r.acc_bias.max_abs_drift.maxCoeff(), true_drift, 0.3 * true_drift + 2e-3);
    for (int p = 0; p < 6; ++p) {
      EXPECT_LT(std::abs(d.e[p]), 3.5 * d.sd[p]) << "seed " << seed << " parameter " << p;
      EXPECT_LT(std::abs(d.e[p]), 2e-4) << "seed " << seed << " parameter " << p;
      ss_drift += d.e[p] * d.e[p];
      ss_const += k.e[p] * k.e[p];
      ++n;
    }
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(std::abs(d.eb(j)), 2e-3) << "seed " << seed;
      EXPECT_LT(std::abs(d.eb(j)), 3.5 * d.sdb(j)) << "seed " << seed;
    }
  }
  const double rms_drift = std::sqrt(ss_drift / n), rms_const = std::sqrt(ss_const / n);
  std::printf("acc misalignment + scale RMS error over the seeds: drift model %.2e, constant bias %.2e\n", rms_drift,
              rms_const);
  EXPECT_LT(rms_drift, 1e-4);             // the 1e-4, as an RMS (see docs: at 3 sigma it needs hours)
  EXPECT_GT(rms_const, 1.5 * rms_drift);  // control: the constant-bias fit on the same records is clearly worse
}
