// Multi-pose calibration (see the header): the method's steps. Input checks, the initial static interval (noise
// level, gyro bias), the accelerometer bias model, the threshold search with the accelerometer fit of each
// threshold, the accelerometer result, the gyroscope stage.
#include "imurt/methods/multi_pose.hpp"

#include <time.h>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "multi_pose_acc.hpp"
#include "multi_pose_detail.hpp"
#include "multi_pose_drift.hpp"
#include "multi_pose_gyro.hpp"
#include "multi_pose_thresholds.hpp"

namespace imurt::methods {

namespace {

using detail::fmt;

// Fails, saying why, when the recording cannot be calibrated.
Status check_inputs(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                    const std::vector<Eigen::Vector3d>& gyr, const MultiPoseOptions& opt, MultiPoseResult& res) {
  if (acc.size() != t.size() || gyr.size() != t.size())
    return fail("acc, gyro and time must have the same number of samples (got " + std::to_string(acc.size()) + ", " +
                std::to_string(gyr.size()) + ", " + std::to_string(t.size()) + ")");
  if (!(opt.gravity > 0) || !std::isfinite(opt.gravity))
    return fail("local gravity must be a positive number of m/s^2");
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!acc[i].allFinite() || !gyr[i].allFinite() || !std::isfinite(t[i]))
      return fail("sample " + std::to_string(i) + " holds a non-finite value");
    // Rule 8: a repeated time (printed coarser than the period) is taken as it is, as imu_tk takes it (a step of 0,
    // then one of two periods: the integrated angle is the same); only a step back is refused.
    if (i > 0 && t[i] < t[i - 1])
      return fail(fmt("time goes backwards: sample %.0f at t = %.9g s follows t = %.9g s", static_cast<double>(i), t[i],
                      t[i - 1]));
    if (i > 0 && t[i] == t[i - 1]) ++res.time_repeats;
  }
  if (res.time_repeats > 0)
    res.warnings.push_back(
        fmt("%.0f timestamps repeat the previous one (times printed coarser than the sample "
            "period): used as they are, as imu_tk does; --gyro-dt S integrates with a fixed step",
            static_cast<double>(res.time_repeats)));
  return {};
}

// The initial static interval, the noise level of a still sensor: given (or imu_tk's 30 s in reference mode), or
// detected. Fails when it cannot be found.
Status initial_static_interval(const std::vector<double>& t, const std::vector<double>& stat, double max_stat,
                               const MultiPoseOptions& opt, MultiPoseResult& res) {
  if (opt.init_static_s || opt.reference_mode) {
    const double dur = opt.init_static_s.value_or(30.0);
    res.init_interval = initial_interval(t, dur);
    if (res.init_interval.size() < 2)
      return fail(fmt("the initial static interval of %.3g s holds fewer than 2 samples", dur));
    res.notes.push_back(fmt("initial static interval: %.3g s given (samples 0..%.0f)", dur,
                            static_cast<double>(res.init_interval.end)));
    return {};
  }
  // The still start is where the window statistic stays within 3x its low (10 %) quantile, the level of a still
  // sensor in a recording dominated by static poses.
  const double floor = statistic_floor(stat, 0.1);
  const std::size_t h = static_cast<std::size_t>(opt.window / 2);
  std::size_t i = h;
  // max_stat guard: noise-free data has a zero floor.
  while (i < stat.size() && stat[i] < 3.0 * floor + 1e-9 * max_stat) ++i;
  if (i <= h + static_cast<std::size_t>(opt.window))
    return fail(
        fmt("the recording does not start with a static period (the acc variance at t = %.3g s is %.3g x "
            "the still level): hold the sensor still for 30-50 s first, or give --init-static",
            t[h] - t[0], floor > 0 ? stat[h] / floor : INFINITY));
  res.init_interval = Interval{0, i - 1};
  res.notes.push_back(
      fmt("initial static interval detected: %.3g s (samples 0..%.0f)", t[i - 1] - t[0], static_cast<double>(i - 1)));
  return {};
}

// Reference mode: the result is written but the command fails (MultiPoseResult::untrusted).
void untrusted(MultiPoseResult& res, const std::string& why) {
  res.warnings.push_back(why + ": imu_tk would take this result; written, but not to be trusted");
  if (res.untrusted.empty()) res.untrusted = why;
}

// Rule 7: residuals far above the sensor's noise are a model that does not fit (a pose that moved, the wrong file,
// a gyro that saturated): the default mode fails, the reference mode warns.
Status noise_check(MultiPoseResult& res, const char* triad, const TriadFit& fit, const MultiPoseOptions& opt,
                   double floor) {
  if (!(fit.noise_ratio > opt.max_noise_ratio) || !(fit.residuals.rms > floor)) return {};
  const std::string why = std::string(triad) +
                          fmt(" residuals are %.3g times the sensor's white noise (at most %.3g expected; RMS %.3g ",
                              fit.noise_ratio, opt.max_noise_ratio, fit.residuals.rms) +
                          fit.residuals.unit + fmt(", above the %.3g that always passes): ", floor) +
                          "the model does not fit the recording (poses not still, a wrong file, saturation)";
  if (!opt.reference_mode) return fail(why);
  untrusted(res, why);
  return {};
}

// CPU time of the calling thread since `start`, s.
double thread_cpu_since(const timespec& start) {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec - start.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - start.tv_nsec);
}

}  // namespace

MultiPoseResult calibrate_multi_pose(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                                     const std::vector<Eigen::Vector3d>& gyr, const MultiPoseOptions& opt) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  MultiPoseResult res;
  timespec cpu0{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu0);
  auto finish = [&]() -> MultiPoseResult& {
    res.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
    res.cpu_seconds = thread_cpu_since(cpu0);
    return res;
  };
  // ---- input checks ----
  res.status = check_inputs(t, acc, gyr, opt, res);
  if (!res.status) return finish();
  const std::vector<double> stat = window_variance_norm(acc, opt.window);
  const auto t_detector = Clock::now();
  if (stat.empty()) {
    res.status = fail("the recording has " + std::to_string(acc.size()) + " samples, fewer than the detector window");
    return finish();
  }
  double max_stat = 0;
  for (double v : stat)
    if (std::isfinite(v)) max_stat = std::max(max_stat, v);
  // ---- initial static interval: the noise level of a still sensor ----
  res.status = initial_static_interval(t, stat, max_stat, opt, res);
  if (!res.status) return finish();
  const Eigen::Vector3d init_var = interval_variance(acc, res.init_interval);
  res.init_variance_norm = init_var.norm();
  // Noise-free (synthetic) data: a still variance of exactly 0 would make every threshold 0.
  const double noise = res.init_variance_norm > 1e-9 * max_stat ? res.init_variance_norm : 1e-9 * max_stat;
  // ---- accelerometer bias model: constant, or drifting with knots about bm.knot_req s apart ----
  detail::BiasModel bm;
  res.status = detail::choose_bias_model(opt, t.back() - t.front(), bm, res.acc_bias.how);
  if (!res.status) return finish();
  // ---- accelerometer: every threshold, the best fit ----
  detail::AccFit best;
  res.status = detail::search_thresholds({t, acc, stat, noise, init_var, bm, opt}, res, best);
  if (!res.status) return finish();
  const detail::AccPoses poses = detail::acc_result(best, t, acc, bm, opt, res);
  res.acc.noise_ratio = detail::acc_noise_ratio(best, opt.gravity, init_var);
  if (opt.reference_mode && !best.s.converged)
    untrusted(res, "accelerometer solver did not converge in " + std::to_string(best.s.iterations) + " iterations (" +
                       best.s.termination + ")");
  res.status = noise_check(res, "accelerometer", res.acc, opt, kAccResidualFloor);
  if (!res.status) return finish();
  // ---- gyroscope ----
  const auto t_acc = Clock::now();
  res.status = detail::gyro_stage({t, acc, gyr, opt, best, poses}, res);
  if (!res.status) return finish();
  res.status = noise_check(res, "gyroscope", res.gyr, opt, kGyroResidualFloor);
  if (!res.status) return finish();
  res.notes.push_back(
      fmt("residual RMS / white noise: accelerometer %.3g, gyroscope %.3g (about 1 when the model "
          "fits; more than %.3g fails)",
          res.acc.noise_ratio, res.gyr.noise_ratio, opt.max_noise_ratio));
  using ms = std::chrono::duration<double, std::milli>;
  res.notes.push_back(fmt("time: detector %.1f ms, accelerometer %.1f ms, gyroscope %.1f ms",
                          ms(t_detector - t_start).count(), ms(t_acc - t_detector).count(),
                          ms(Clock::now() - t_acc).count()));
  return finish();
}

}  // namespace imurt::methods
