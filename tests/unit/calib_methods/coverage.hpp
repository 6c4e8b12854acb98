// Honesty of the reported standard deviations: over seeded simulator runs, how often the true error of each
// parameter lies within 3 reported sigmas.
#pragma once

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "imurt/calib/methods/multi_pose.hpp"
#include "sim_common.hpp"

namespace coverage {

struct Result {
  double fraction_all = 0;              ///< over all (run, parameter) pairs
  double worst_param = 1;               ///< lowest per-parameter fraction
  double worst_acc = 1, worst_gyr = 1;  ///< lowest per-parameter fraction, accelerometer (9) / gyroscope (9)
  double acc_all_within_1e4 = 0;        ///< fraction of runs with all 6 acc misalignment / scale errors < 1e-4
  std::string text;
};

/// The recording protocol and the bias model (defaults: the short protocol of the existing runs).
struct Protocol {
  double hold_min_s = 2.0, hold_max_s = 4.0;  ///< still time per pose (the simulator's default)
  std::optional<double> acc_bias_knot_s;      ///< unset: automatic
};

inline Result run(int seeds, int poses, unsigned first_seed, const Protocol& proto = {}) {
  namespace m = imurt::calib::methods;
  // Parameters: acc a_yz a_zy a_zx K(3) b(3); gyro 6 misalignments, K(3).
  const int P = 18;
  int inside[P] = {0}, total = 0, failed = 0, acc_within = 0;
  for (int s = 0; s < seeds; ++s) {
    auto cfg = imurt::sim::default_config();
    cfg.profile.type = imurt::sim::ProfileType::kMultiPose;
    cfg.profile.poses = poses;
    cfg.profile.initial_static_s = 30;
    cfg.profile.hold_min_s = proto.hold_min_s;
    cfg.profile.hold_max_s = proto.hold_max_s;
    cfg.seed = first_seed + static_cast<unsigned>(s);
    const auto run = simrec::record(cfg);
    m::MultiPoseOptions o;
    o.gravity = cfg.gravity;
    o.acc_bias_knot_s = proto.acc_bias_knot_s;
    const auto r = m::calibrate_multi_pose(run.t, run.acc, run.gyr, o);
    if (!r.ok) {
      ++failed;
      continue;
    }
    ++total;
    double err[P], sd[P];
    const int ai[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (int k = 0; k < 3; ++k) {
      err[k] = r.acc.model.T(ai[k][0], ai[k][1]) - run.acc_truth.T(ai[k][0], ai[k][1]);
      sd[k] = r.acc.std.T(ai[k][0], ai[k][1]);
      err[3 + k] = r.acc.model.K(k) - run.acc_truth.K(k);
      sd[3 + k] = r.acc.std.K(k);
      err[6 + k] = r.acc.model.b(k) - run.acc_bias_seen(k);
      sd[6 + k] = r.acc.std.b(k);
      err[15 + k] = r.gyr.model.K(k) - run.gyr_truth.K(k);
      sd[15 + k] = r.gyr.std.K(k);
    }
    const int gi[6][2] = {{0, 1}, {0, 2}, {1, 2}, {1, 0}, {2, 0}, {2, 1}};
    for (int k = 0; k < 6; ++k) {
      err[9 + k] = r.gyr.model.T(gi[k][0], gi[k][1]) - run.gyr_truth.T(gi[k][0], gi[k][1]);
      sd[9 + k] = r.gyr.std.T(gi[k][0], gi[k][1]);
    }
    for (int p = 0; p < P; ++p)
      if (std::abs(err[p]) <= 3 * sd[p]) ++inside[p];
    bool acc_in = true;
    for (int p = 0; p < 6; ++p)  // misalignments absolute, scales relative
      acc_in = acc_in && std::abs(p < 3 ? err[p] : err[p] / run.acc_truth.K(p - 3)) < 1e-4;
    if (acc_in) ++acc_within;
  }
  Result res;
  int sum = 0;
  char buf[256];
  res.text = "coverage of 3 sigma over " + std::to_string(total) + " runs (" + std::to_string(failed) + " failed):";
  static const char* names[P] = {"acc a_yz", "acc a_zy", "acc a_zx", "acc s_x",  "acc s_y",  "acc s_z",
                                 "acc b_x",  "acc b_y",  "acc b_z",  "gyr g_yz", "gyr g_zy", "gyr g_zx",
                                 "gyr g_xz", "gyr g_xy", "gyr g_yx", "gyr s_x",  "gyr s_y",  "gyr s_z"};
  for (int p = 0; p < P; ++p) {
    sum += inside[p];
    const double f = total ? static_cast<double>(inside[p]) / total : 0.0;
    res.worst_param = std::min(res.worst_param, f);
    (p < 9 ? res.worst_acc : res.worst_gyr) = std::min(p < 9 ? res.worst_acc : res.worst_gyr, f);
    std::snprintf(buf, sizeof buf, "%s %s %.2f", p % 6 == 0 ? "\n " : ",", names[p], f);
    res.text += buf;
  }
  res.acc_all_within_1e4 = total ? static_cast<double>(acc_within) / total : 0.0;
  std::snprintf(buf, sizeof buf, "\n runs with all 6 acc misalignment/scale errors < 1e-4: %d of %d", acc_within,
                total);
  res.text += buf;
  res.text += "\n";
  res.fraction_all = total ? static_cast<double>(sum) / (total * P) : 0.0;
  if (failed) res.fraction_all = 0;  // a failed run is not an honest result
  return res;
}

}  // namespace coverage
