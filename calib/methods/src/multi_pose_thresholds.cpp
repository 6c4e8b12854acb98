// Multi-pose calibration: the threshold search over the static detector.
#include "multi_pose_thresholds.hpp"

#include <cmath>
#include <limits>

namespace imurt::methods::detail {

namespace {

// Observations of one threshold's intervals: reference, the first n_use samples of each (weight 1); default, the
// interval means weighted by sqrt(sample count), with their mean times. means: the interval means.
AccInput acc_observations(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                          const std::vector<Interval>& ivs, bool ref, std::size_t n_use,
                          std::vector<Eigen::Vector3d>& means) {
  AccInput in;
  if (!t.empty()) in.t0 = t.front();
  for (std::size_t s = 0; s < ivs.size(); ++s) {
    means.push_back(interval_mean(acc, ivs[s]));
    if (ref) {
      for (std::size_t j = ivs[s].start; j < ivs[s].start + n_use; ++j) {
        in.obs.push_back(acc[j]);
        in.weight.push_back(1.0);
        in.pose.push_back(s);
      }
    } else {
      in.obs.push_back(means.back());
      in.weight.push_back(std::sqrt(static_cast<double>(ivs[s].size())));
      in.pose.push_back(s);
      in.t.push_back(mean_time(t, ivs[s]));
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      for (std::size_t j = ivs[s].start; j <= ivs[s].end; ++j) {
        const Eigen::Vector3d d = acc[j] - means.back();
        S += d * d.transpose();
      }
      in.scatter.push_back(S);
      in.scatter_dof.push_back(static_cast<double>(ivs[s].size()) - 1.0);
      in.span.push_back(t[ivs[s].end] - t[ivs[s].start]);
    }
  }
  return in;
}

// Score of a solved fit and the trial's note (iterations, rejected poses, bias model).
void score_trial(const AccFit& fit, bool ref, double g, ThresholdTrial& tr, std::string& fail_detail) {
  tr.solved = true;
  if (ref) {
    tr.score = fit.s.final_cost;
  } else if (fit.u.ok) {
    tr.score = relative_uncertainty(fit.s.p, fit.u.std, g);
  } else {
    tr.score = std::numeric_limits<double>::infinity();
    tr.note = "solved, but " + fit.u.why;
    fail_detail = fit.u.why;
  }
  if (tr.note.empty())
    tr.note = std::to_string(fit.s.iterations) + " iterations" +
              (fit.rejected.empty() ? "" : ", rejected poses " + interval_list(fit.rejected));
  if (fit.s.drift.on())
    tr.note += ", bias knots every " + fmt("%.0f s", (fit.in.tau[1] - fit.in.tau[0]));
  else if (!fit.knot_why.empty())
    tr.note += ", constant bias (" + fit.knot_why + ")";
}

// Threshold k: its static intervals, observations, initial guess and knots, the solve, outlier rejection (default
// mode), uncertainty and score. False (tr.note says why) when it yields no solution.
bool fit_threshold(const ThresholdSearch& cx, int k, ThresholdTrial& tr, AccFit& fit, std::string& fail_detail) {
  const MultiPoseOptions& opt = cx.opt;
  const bool ref = opt.reference_mode;
  const std::size_t n_use = opt.min_interval_samples;  // reference: first n samples; both: minimum interval length
  tr.k = k;
  tr.threshold = k * cx.noise;
  const auto runs = detect_static(cx.stat, tr.threshold);
  fit.ivs = keep_long(runs, n_use);
  tr.runs = runs.size();
  tr.intervals = fit.ivs.size();
  if (fit.ivs.size() < opt.min_intervals) {
    tr.note = "fewer than " + std::to_string(opt.min_intervals) + " intervals of >= " + std::to_string(n_use) +
              " samples: skipped";
    return false;
  }
  std::vector<Eigen::Vector3d> means;
  fit.in = acc_observations(cx.t, cx.acc, fit.ivs, ref, n_use, means);
  Vec9 p0;
  if (ref) {
    p0 = acc_params(opt.acc_guess);
  } else {
    const Expected<corrector::TriadModel> guess = ellipsoid_initial_guess(means, opt.gravity);
    if (!guess) {
      tr.note = "no initial guess: " + guess.error().message;
      fail_detail = guess.error().message;
      return false;
    }
    p0 = acc_params(*guess);
    KnotPlan plan = plan_knots(cx.bm, opt, cx.t.front(), cx.t.back(), fit.in.t, means, *guess, cx.init_var);
    fit.in.tau = std::move(plan.tau);
    fit.in.prior_w = plan.prior_w;
    fit.in.rw = opt.acc_bias_rw;
    fit.knot_why = std::move(plan.why);
  }
  fit.s = solve_acc(fit.in, opt.gravity, p0, opt.max_iterations);
  if (fit.s.ok && !ref) fit.rejected = reject_acc_outliers(fit.in, fit.s, opt.gravity, opt, fit.ivs.size());
  tr.final_cost = fit.s.final_cost;
  if (!fit.s.ok) {
    tr.note = "solver failed: " + fit.s.termination;
    return false;
  }
  if (!fit.s.converged && !ref) {
    tr.note = "solver did not converge in " + std::to_string(fit.s.iterations) + " iterations: " + fit.s.termination;
    fail_detail = tr.note;
    return false;
  }
  double sigma2 = 0;
  fit.u = acc_uncertainty(fit.in, opt.gravity, fit.s.p, fit.s.drift, sigma2);
  score_trial(fit, ref, opt.gravity, tr, fail_detail);
  fit.score = tr.score;
  fit.rank = cx.bm.knot_intervals_req > 0 && !fit.s.drift.on() ? 1 : 0;
  return true;
}

// Why no threshold gave a determined accelerometer: every trial, the last failure, what the protocol needs.
std::string search_failure(const MultiPoseResult& res, const AccFit& best, const std::string& fail_detail,
                           const MultiPoseOptions& opt) {
  const std::size_t n_use = opt.min_interval_samples;
  std::string counts;
  for (const auto& tr : res.trials)
    counts += "\n  k=" + std::to_string(tr.k) + " (threshold " + fmt("%.4g", tr.threshold) +
              "): " + std::to_string(tr.runs) + " still runs, " + std::to_string(tr.intervals) +
              " of >= " + std::to_string(n_use) + " samples" + (tr.note.empty() ? "" : ": " + tr.note);
  std::string error = "accelerometer calibration not possible with this recording:" + counts +
                      (fail_detail.empty() ? "" : "\n  last failure: " + fail_detail) +
                      "\n  the protocol needs >= " + std::to_string(opt.min_intervals) +
                      " still attitudes of >= " + std::to_string(n_use) + " samples each (e.g. 36-50 poses held 1-4 s)";
  if (res.chosen_k != 0 && !best.u.ok && !best.u.weakest.empty())
    error += "; weakest parameter combination: " + best.u.weakest;
  return error;
}

}  // namespace

Status search_thresholds(const ThresholdSearch& cx, MultiPoseResult& res, AccFit& best) {
  const bool ref = cx.opt.reference_mode;
  std::string fail_detail;
  for (int k = cx.opt.k_min; k <= cx.opt.k_max; ++k) {
    if (cx.opt.progress)
      cx.opt.progress("accelerometer: threshold k = " + std::to_string(k) + " (" + std::to_string(cx.opt.k_min) + ".." +
                      std::to_string(cx.opt.k_max) + ")");
    ThresholdTrial tr;
    AccFit fit;
    const bool solved = fit_threshold(cx, k, tr, fit, fail_detail);
    res.trials.push_back(tr);
    if (!solved) continue;
    const bool better =
        ref ? tr.score < best.score || best.score == std::numeric_limits<double>::infinity()
            : std::isfinite(tr.score) && (fit.rank < best.rank || (fit.rank == best.rank && tr.score < best.score));
    if (better) {
      best = std::move(fit);
      res.chosen_k = k;
    }
  }
  if (res.chosen_k == 0 || (!ref && !best.u.ok)) return fail(search_failure(res, best, fail_detail, cx.opt));
  return {};
}

}  // namespace imurt::methods::detail
