// Readable report of a multi-pose calibration.
#include <cmath>
#include <cstdio>
#include <string>

#include "imurt/methods/multi_pose.hpp"

namespace imurt::methods {
namespace {

template <typename... A>
void line(std::string& o, const char* f, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a...);
  o += buf;
}

void triad(std::string& o, const char* name, const TriadFit& f, const char* out_unit, bool gyro) {
  o += std::string(name) + ":\n";
  line(o, "  LM: %d iterations, cost %.6g -> %.6g, condition number %.3g\n", f.iterations, f.initial_cost,
       f.residuals.final_cost, f.condition_number);
  o += "  termination: " + f.termination + "\n";
  o += "  T (misalignment, unit diagonal) +- 1 sigma:\n";
  for (int r = 0; r < 3; ++r) {
    o += "    ";
    for (int c = 0; c < 3; ++c) line(o, "% .8f (%.1e)  ", f.model.T(r, c), f.std.T(r, c));
    o += "\n";
  }
  o +=
      std::string("  K (scale, ") + out_unit + " per raw unit) +- 1 sigma, and 1/K (raw units per " + out_unit + "):\n";
  for (int j = 0; j < 3; ++j)
    line(o, "    %c: %.10g (%.2e, rel %.2e)   1/K = %.6g\n", "xyz"[j], f.model.K(j), f.std.K(j),
         f.std.K(j) / std::abs(f.model.K(j)), 1.0 / f.model.K(j));
  o += std::string("  b (bias, raw units) +- 1 sigma") + (gyro ? " (mean over the initial static interval)" : "") +
       ":\n";
  for (int j = 0; j < 3; ++j) line(o, "    %c: %.8g (%.2e)\n", "xyz"[j], f.model.b(j), f.std.b(j));
  line(o, "  residual RMS %.4g, max %.4g ", f.residuals.rms, f.residuals.max_abs);
  o += "[" + f.residuals.unit + "] over " + std::to_string(f.residuals.count) + " residuals\n";
  o += std::string("  residual RMS per ") + (gyro ? "rotation (pose i -> i+1)" : "pose") + ":";
  for (std::size_t i = 0; i < f.residuals.per_pose_rms.size(); ++i) {
    if (i % 8 == 0) o += "\n   ";
    line(o, " %3.0f:%.2e", static_cast<double>(i), f.residuals.per_pose_rms[i]);
  }
  o += "\n";
  if (!f.weakest_direction.empty()) o += "  weakest parameter combination: " + f.weakest_direction + "\n";
}

}  // namespace

std::string format_report(const MultiPoseResult& r, const MultiPoseOptions& opt) {
  std::string o;
  o += std::string("multi-pose calibration (") +
       (opt.reference_mode ? "reference mode: imu_tk behaviour" : "default mode") + ")\n";
  line(o, "local gravity %.6g m/s^2, detector window %d samples, min interval %.0f samples, min intervals %.0f\n",
       opt.gravity, opt.window, static_cast<double>(opt.min_interval_samples), static_cast<double>(opt.min_intervals));
  for (const auto& n : r.notes) o += "  " + n + "\n";
  line(o, "initial static variance norm %.6g (raw units^2)\n", r.init_variance_norm);
  o += "static detector, threshold = k x that norm:\n";
  for (const auto& t : r.trials) {
    line(o, "  k=%2d threshold %-11.5g runs %3.0f  intervals %3.0f", t.k, t.threshold, static_cast<double>(t.runs),
         static_cast<double>(t.intervals));
    if (t.solved) line(o, "  cost %-11.5g score %-11.5g", t.final_cost, t.score);
    o += (t.k == r.chosen_k ? "  <- chosen  " : "  ") + t.note + "\n";
  }
  if (!r.status) {
    o += "FAILED: " + r.status.error().message + "\n";
  } else {
    line(o, "chosen k = %d: %.0f static intervals; ", r.chosen_k, static_cast<double>(r.intervals.size()));
    o += std::string("selection by ") +
         (opt.reference_mode ? "lowest final cost" : "smallest relative parameter uncertainty") + "\n";
    triad(o, "accelerometer (m/s^2)", r.acc, "m/s^2", false);
    const auto& ab = r.acc_bias;
    if (!ab.how.empty()) o += "  bias model: " + ab.how + "\n";  // default mode only
    if (ab.modelled) {
      line(o, "  b(t) piecewise linear, %.0f knots %.4g s apart; b above is its mean over the poses' still samples\n",
           static_cast<double>(ab.knot_t_s.size()), ab.knot_spacing_s);
      const Eigen::Vector3d d = ab.max_abs_drift.cwiseProduct(r.acc.model.K.cwiseAbs());
      line(o, "  max |b(t) - b| (raw units): %.4g %.4g %.4g (x K: %.3g %.3g %.3g m/s^2)\n", ab.max_abs_drift(0),
           ab.max_abs_drift(1), ab.max_abs_drift(2), d(0), d(1), d(2));
      o += "  b(t) at the knots (t s: x y z, raw units):";
      for (std::size_t k = 0; k < ab.knot_t_s.size(); ++k)
        line(o, "\n    %8.1f: %.8g %.8g %.8g", ab.knot_t_s[k] - ab.knot_t_s[0], ab.knot_b[k](0), ab.knot_b[k](1),
             ab.knot_b[k](2));
      o += "\n";
    }
    triad(o, "gyroscope (rad/s)", r.gyr, "rad/s", true);
  }
  if (!r.warnings.empty()) {
    o += "warnings:\n";
    for (const auto& w : r.warnings) o += "  - " + w + "\n";
  }
  line(o, "calibration time %.3f s wall, %.3f s CPU\n", r.seconds, r.cpu_seconds);
  return o;
}

}  // namespace imurt::methods
