// Multi-pose calibration, private: the threshold search. Every threshold k = k_min..k_max of the static detector
// yields static intervals; the accelerometer is fitted on each, and the best fit is kept (reference: lowest final
// cost; default: the requested bias model first, then the smallest relative uncertainty).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "multi_pose_acc.hpp"
#include "multi_pose_drift.hpp"

namespace imurt::methods::detail {

/// What every threshold's fit reads.
struct ThresholdSearch {
  const std::vector<double>& t;
  const std::vector<Eigen::Vector3d>& acc;
  const std::vector<double>& stat;  // static detector statistic
  double noise = 0;                 // threshold unit (variance norm of the initial still interval)
  Eigen::Vector3d init_var;         // per-axis variance of the initial still interval
  const BiasModel& bm;
  const MultiPoseOptions& opt;
};

/// Tries every threshold (res.trials) and keeps the best fit in `best` (res.chosen_k); fails, saying why for each
/// threshold, when none yields a determined accelerometer.
[[nodiscard]] Status search_thresholds(const ThresholdSearch& cx, MultiPoseResult& res, AccFit& best);

}  // namespace imurt::methods::detail
