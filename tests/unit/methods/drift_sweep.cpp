// Measurement tool (not a test): accelerometer misalignment / scale / bias errors of the multi-pose fit on the
// simulator with the IG1 noise, constant vs drifting bias, over seeds. Arguments:
//   drift_sweep POSES HOLD_S SEEDS FIRST_SEED KNOT_S [KNOT_S ...]   (KNOT_S 0: constant; -1: automatic)
// Env RW=0 switches the bias random walk off; ACC_RW=K gives the fit a random-walk prior on the knots (K in
// m/s^2/sqrt(s)); HZ=R simulates at R Hz (default: the simulator's 100 Hz).
// Env SIX_FACE=1: coverage::run_six_face instead (2 threads), POSES = face cycles, HOLD_S = hold per face (the knot
// arguments are then ignored; the errors are the 6 off-diagonals of T and the 3 relative scales).
// Env COVERAGE=1: coverage::run instead (first KNOT_S only, 2 threads): 3-sigma coverage of the 18 parameters
// (ACC_RW and HZ apply there and with SIX_FACE=1 (HZ), RW=0 does not: coverage keeps the IG1 random walk).
// Prints one line per (seed, knot) and an RMS summary per knot.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "coverage.hpp"
#include "imurt/methods/multi_pose.hpp"
#include "sim_common.hpp"

namespace m = imurt::methods;

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: drift_sweep POSES HOLD_S SEEDS FIRST_SEED KNOT_S...\n");
    return 2;
  }
  const int poses = std::atoi(argv[1]);
  const double hold = std::atof(argv[2]);
  const int seeds = std::atoi(argv[3]);
  const unsigned first = static_cast<unsigned>(std::atoi(argv[4]));
  if (std::getenv("SIX_FACE")) {
    const double hz = std::getenv("HZ") ? std::atof(std::getenv("HZ")) : 100.0;
    const auto c = coverage::run_six_face(seeds, poses, hold, first, 2, hz);
    std::printf("SIX_FACE cycles %d hold %g: %s", poses, hold, c.text.c_str());
    return 0;
  }
  if (std::getenv("COVERAGE")) {  // coverage::run (the tests' figures: 3-sigma coverage of all 18 parameters)
    coverage::Protocol p;
    p.hold_min_s = hold * 0.8;
    p.hold_max_s = hold * 1.2;
    if (const double k = std::atof(argv[5]); k >= 0) p.acc_bias_knot_s = k;
    if (const char* k = std::getenv("ACC_RW")) p.acc_bias_rw = std::atof(k);
    if (const char* hz = std::getenv("HZ")) p.rate_hz = std::atof(hz);
    p.threads = 2;
    const auto c = coverage::run(seeds, poses, first, p);
    std::printf("COVERAGE poses %d hold %g knot %s rw %g: %s", poses, hold, argv[5], p.acc_bias_rw, c.text.c_str());
    return 0;
  }
  std::vector<double> knots;
  for (int i = 5; i < argc; ++i) knots.push_back(std::atof(argv[i]));
  std::vector<double> ss(knots.size(), 0.0), ssb(knots.size(), 0.0), sz(knots.size(), 0.0), mx(knots.size(), 0.0);
  std::vector<int> all_in(knots.size(), 0);
  for (int s = 0; s < seeds; ++s) {
    auto cfg = imurt::sim::default_config();
    cfg.profile.type = imurt::sim::ProfileType::kMultiPose;
    cfg.profile.poses = poses;
    cfg.profile.initial_static_s = 30;
    cfg.profile.hold_min_s = hold * 0.8;
    cfg.profile.hold_max_s = hold * 1.2;
    cfg.seed = first + static_cast<unsigned>(s);
    if (const char* rw = std::getenv("RW")) cfg.acc.random_walk *= std::atof(rw);
    if (const char* hz = std::getenv("HZ")) cfg.rate_hz = std::atof(hz);
    const auto run = simrec::record(cfg);
    for (std::size_t q = 0; q < knots.size(); ++q) {
      m::MultiPoseOptions o;
      o.gravity = cfg.gravity;
      if (const char* k = std::getenv("ACC_RW")) o.acc_bias_rw = std::atof(k);
      if (knots[q] >= 0) o.acc_bias_knot_s = knots[q];
      const auto r = m::calibrate_multi_pose(run.t, run.acc, run.gyr, o);
      if (!r.status) {
        std::printf("seed %llu knot %g: FAILED %s\n", static_cast<unsigned long long>(cfg.seed), knots[q],
                    r.status.error().message.c_str());
        continue;
      }
      const int ai[3][2] = {{0, 1}, {0, 2}, {1, 2}};
      double e[6], sd[6], emax = 0, zmax = 0;
      for (int k = 0; k < 3; ++k) {
        e[k] = r.acc.model.T(ai[k][0], ai[k][1]) - run.acc_truth.T(ai[k][0], ai[k][1]);
        sd[k] = r.acc.std.T(ai[k][0], ai[k][1]);
        e[3 + k] = r.acc.model.K(k) / run.acc_truth.K(k) - 1.0;
        sd[3 + k] = r.acc.std.K(k) / run.acc_truth.K(k);
      }
      for (int k = 0; k < 6; ++k) {
        ss[q] += e[k] * e[k];
        emax = std::max(emax, std::abs(e[k]));
        zmax = std::max(zmax, std::abs(e[k]) / sd[k]);
      }
      const Eigen::Vector3d eb = r.acc.model.b - run.acc_bias_seen;
      ssb[q] += eb.squaredNorm();
      mx[q] = std::max(mx[q], emax);
      if (emax < 1e-4) ++all_in[q];
      for (int k = 0; k < 6; ++k) sz[q] += std::pow(e[k] / sd[k], 2);
      std::printf(
          "seed %llu knot %g (%s, %zu knots, T %.0f s): max err %.2e |z|max %.2f sd %.1e..%.1e  b err %.1e  "
          "drift %.1e  cpu %.2f s\n",
          static_cast<unsigned long long>(cfg.seed), knots[q], r.acc_bias.modelled ? "drift" : "const",
          r.acc_bias.knot_t_s.size(), run.t.back() - run.t.front(), emax, zmax, std::min({sd[0], sd[3]}),
          std::max({sd[2], sd[5]}), eb.cwiseAbs().maxCoeff(), r.acc_bias.max_abs_drift.maxCoeff(), r.cpu_seconds);
      std::fflush(stdout);
    }
  }
  for (std::size_t q = 0; q < knots.size(); ++q)
    std::printf(
        "SUMMARY poses %d hold %g knot %g: rms err (6 params) %.2e, max %.2e, all<1e-4 %d/%d, rms z %.2f, "
        "rms b err %.2e\n",
        poses, hold, knots[q], std::sqrt(ss[q] / (6.0 * seeds)), mx[q], all_in[q], seeds,
        std::sqrt(sz[q] / (6.0 * seeds)), std::sqrt(ssb[q] / (3.0 * seeds)));
  return 0;
}
