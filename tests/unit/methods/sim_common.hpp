// Recordings from the simulator (imurt::sim, in process) with the truth the calibration should recover.
#pragma once

#include <vector>

#include "imurt/corrector/model.hpp"
#include "imurt/sim/config.hpp"
#include "imurt/sim/generator.hpp"

namespace simrec {

struct Run {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> acc, gyr;
  imurt::corrector::TriadModel acc_truth, gyr_truth;
  /// The bias a calibration can observe: b plus the random walk, averaged over the still samples (acc) and over the
  /// initial still period (gyro), since the simulated bias drifts (IG1 random walk) during the recording.
  Eigen::Vector3d acc_bias_seen = Eigen::Vector3d::Zero(), gyr_bias_seen = Eigen::Vector3d::Zero();
  /// True acc bias (b plus the random walk) at every sample, raw units.
  std::vector<Eigen::Vector3d> acc_bias_true;
};

inline Run record(const imurt::sim::SimConfig& cfg) {
  Run run;
  imurt::sim::Generator gen(cfg);
  imurt::sim::TrueSample t;
  imurt::sim::RawSample r;
  std::size_t n_static = 0, n_init = 0;
  while (gen.next(t, r)) {
    run.t.push_back(t.t);
    run.acc.push_back(r.acc);
    run.gyr.push_back(r.gyr);
    run.acc_bias_true.push_back(gen.acc_model().last_bias());
    if (t.motion.is_static) {
      run.acc_bias_seen += gen.acc_model().last_bias();
      ++n_static;
    }
    if (t.t < cfg.profile.initial_static_s - 1.0) {
      run.gyr_bias_seen += gen.gyr_model().last_bias();
      ++n_init;
    }
  }
  if (n_static) run.acc_bias_seen /= static_cast<double>(n_static);
  if (n_init) run.gyr_bias_seen /= static_cast<double>(n_init);
  run.acc_truth = {cfg.acc.T, cfg.acc.K, cfg.acc.b};
  run.gyr_truth = {cfg.gyr.T, cfg.gyr.K, cfg.gyr.b};
  return run;
}

}  // namespace simrec
