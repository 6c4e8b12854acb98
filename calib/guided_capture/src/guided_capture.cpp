// Guided capture state machine (see guided_capture.hpp).
#include "imurt/guided_capture/guided_capture.hpp"

#include <algorithm>
#include <cmath>

#include "imurt/methods/static_detector.hpp"
#include "imurt/text/format.hpp"

namespace imurt::guided_capture {
namespace {

constexpr double kRadToDeg = 180.0 / kPi;

}  // namespace

const char* GuidedCapture::face_name(int face) noexcept {
  static const char* kNames[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  return face >= 0 && face < 6 ? kNames[face] : "?";
}

GuidedCapture::GuidedCapture(const GuidedCaptureOptions& opt) : opt_(opt) {
  int w = std::max(opt_.window, 11);
  if (w % 2 == 0) ++w;
  opt_.window = w;
  h_ = w / 2;
  ring_.assign(static_cast<std::size_t>(w), Eigen::Vector3d::Zero());
  ring_t_.assign(static_cast<std::size_t>(w), 0);
  status_.target = opt_.method == GuidedMethod::kSixFace ? 6 : opt_.poses;
  status_.needed_s = opt_.init_static_s;
  set_instruction();
}

std::vector<std::string> GuidedCapture::take_events() {
  std::vector<std::string> e;
  e.swap(events_);
  return e;
}

void GuidedCapture::set_instruction() {
  std::string s;
  const bool six = opt_.method == GuidedMethod::kSixFace;
  switch (status_.phase) {
    case GuidedPhase::kInitialRest:
      s = six ? text::format("Place the IMU on a face (e.g. +Z up) and keep it perfectly still for %g s (initial rest)",
                             opt_.init_static_s)
              : text::format("Put the IMU down and keep it perfectly still for %g s (initial rest)",
                             opt_.init_static_s);
      break;
    case GuidedPhase::kMove:
    case GuidedPhase::kHold:
      if (six) {
        int next = 0;
        while (next < 6 && faces_[static_cast<std::size_t>(next)]) ++next;
        s = text::format("Place axis %s up and hold still for %g s: %d of 6 faces done", face_name(next), opt_.hold_s,
                         status_.done);
      } else {
        s = text::format("Rotate to a new attitude and hold still for %g s: %d of ~%d done", opt_.hold_s, status_.done,
                         opt_.poses);
      }
      break;
    case GuidedPhase::kDone:
      s = six ? std::string("Done: all 6 faces captured")
              : text::format("Done: %d poses captured after the initial rest", status_.done);
      break;
  }
  if (s != status_.instruction) {
    status_.instruction = s;
    changed_ = true;
  }
}

bool GuidedCapture::try_accept(const Eigen::Vector3d& mean, std::uint64_t first, std::uint64_t last) {
  const double norm = mean.norm();
  if (!(norm > 0)) {
    events_.emplace_back("zero acceleration mean: is the accelerometer output on?");
    return false;
  }
  const Eigen::Vector3d u = mean / norm;
  if (opt_.method == GuidedMethod::kSixFace) {
    Eigen::Index axis = 0;
    u.cwiseAbs().maxCoeff(&axis);
    const double tilt = std::acos(std::min(1.0, std::abs(u(axis)))) * kRadToDeg;
    const int face = static_cast<int>(2 * axis) + (u(axis) < 0 ? 1 : 0);
    if (tilt > opt_.max_face_tilt_deg) {
      events_.push_back(
          text::format("axis %s is %.0f deg from vertical: place a face flat on the table", face_name(face), tilt));
      return false;
    }
    if (faces_[static_cast<std::size_t>(face)]) {
      int next = 0;
      while (next < 6 && faces_[static_cast<std::size_t>(next)]) ++next;
      events_.push_back(text::format("face %s up is already captured: place %s up", face_name(face), face_name(next)));
      return false;
    }
    faces_[static_cast<std::size_t>(face)] = true;
    ++status_.done;
    intervals_.push_back({first, last, mean, std::string(face_name(face)) + " up"});
    events_.push_back(
        text::format("face %s up captured (%d of 6, tilt %.1f deg)", face_name(face), status_.done, tilt));
    if (status_.done >= 6) status_.phase = GuidedPhase::kDone;
    return true;
  }
  // Multi-pose: the new attitude must differ from every earlier one (the initial rest included).
  double min_angle = 180.0;
  const GuidedInterval* closest = nullptr;
  for (const auto& iv : intervals_) {
    const double c = std::clamp(u.dot(iv.mean.normalized()), -1.0, 1.0);
    const double a = std::acos(c) * kRadToDeg;
    if (a < min_angle) {
      min_angle = a;
      closest = &iv;
    }
  }
  if (closest && min_angle < opt_.min_pose_angle_deg) {
    events_.push_back(text::format("attitude too similar to %s (%.1f deg apart, want >= %.0f): rotate further",
                                   closest->label.c_str(), min_angle, opt_.min_pose_angle_deg));
    return false;
  }
  ++status_.done;
  intervals_.push_back({first, last, mean, text::format("pose %d", status_.done)});
  events_.push_back(text::format("pose %d of ~%d captured (%.0f deg from the nearest earlier attitude)", status_.done,
                                 opt_.poses, closest ? min_angle : 180.0));
  if (status_.done >= opt_.poses) status_.phase = GuidedPhase::kDone;
  return true;
}

bool GuidedCapture::feed(Nanoseconds t_ns, const Eigen::Vector3d& acc) {
  const std::size_t w = ring_.size();
  ring_[n_ % w] = acc;
  ring_t_[n_ % w] = t_ns;
  ++n_;

  // Window statistic of the centre sample (n_ - 1 - h): the detector's own, over the ring (its order does not
  // matter: the window is the same set of samples).
  bool have_stat = n_ >= w;
  double stat = 0;
  std::uint64_t centre = 0;
  Eigen::Vector3d acc_c = Eigen::Vector3d::Zero();
  if (have_stat) {
    stat = methods::window_statistic(ring_);
    centre = n_ - 1 - static_cast<std::uint64_t>(h_);
    acc_c = ring_[centre % w];
    status_.statistic = stat;
  }

  if (status_.phase == GuidedPhase::kInitialRest) {
    if (rest_n_ == 0) {
      rest_first_ = n_ - 1;
      rest_t0_ = t_ns;
      rest_mean_.setZero();
      rest_m2_.setZero();
      rest_stats_.clear();
    }
    ++rest_n_;
    const Eigen::Vector3d d = acc - rest_mean_;
    rest_mean_ += d / static_cast<double>(rest_n_);
    rest_m2_ += d.cwiseProduct(acc - rest_mean_);
    // Only windows lying entirely inside the rest describe it.
    if (have_stat && centre >= rest_first_ + static_cast<std::uint64_t>(h_)) rest_stats_.push_back(stat);
    status_.still_s = static_cast<double>(t_ns - rest_t0_) * 1e-9;
    status_.needed_s = opt_.init_static_s;
    if (status_.still_s >= opt_.init_static_s && rest_stats_.size() >= 3 && rest_n_ >= w) {
      std::vector<double> s = rest_stats_;
      std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
      const double median = s[s.size() / 2];
      const double n0 = (rest_m2_ / static_cast<double>(rest_n_ - 1)).norm();
      const auto above = static_cast<std::size_t>(
          std::count_if(rest_stats_.begin(), rest_stats_.end(), [&](double x) { return x > opt_.k * median; }));
      // A still IMU: the whole-rest variance is close to the window variance and no window stands out.
      if (n0 > 4.0 * median || above * 100 > rest_stats_.size()) {
        ++status_.restarts;
        events_.push_back(
            text::format("the IMU moved during the initial rest (rest variance %.1fx the window noise, %zu "
                         "moving windows): keep it still; restarting the %g s rest",
                         median > 0 ? n0 / median : 0.0, above, opt_.init_static_s));
        rest_n_ = 0;
        changed_ = true;
      } else {
        status_.threshold = std::max(opt_.k * n0, 1e-12);
        intervals_.push_back({rest_first_, n_ - 1, rest_mean_, "initial rest"});
        events_.push_back(text::format("initial rest done: %.1f s, noise %.3g (acc unit^2), static threshold %.3g",
                                       status_.still_s, n0, status_.threshold));
        if (opt_.method == GuidedMethod::kSixFace) try_accept(rest_mean_, rest_first_, n_ - 1);
        if (status_.phase != GuidedPhase::kDone) status_.phase = GuidedPhase::kMove;
        moved_since_accept_ = false;
        in_run_ = false;
        status_.needed_s = opt_.hold_s;
        status_.still_s = 0;
        changed_ = true;
      }
    }
    set_instruction();
    const bool c = changed_ || !events_.empty();
    changed_ = false;
    return c;
  }

  if (status_.phase == GuidedPhase::kDone || !have_stat) {
    const bool c = changed_ || !events_.empty();
    changed_ = false;
    return c;
  }

  status_.is_static = stat < status_.threshold;
  if (!status_.is_static) {
    in_run_ = false;
    moved_since_accept_ = true;
    status_.still_s = 0;
    status_.phase = GuidedPhase::kMove;
  } else {
    if (!in_run_) {
      in_run_ = true;
      run_reported_ = false;
      run_first_ = centre;
      run_t0_ = ring_t_[n_ % w];  // oldest sample of the first still window: the still time the user sees
      run_sum_.setZero();
      run_n_ = 0;
    }
    run_sum_ += acc_c;
    ++run_n_;
    status_.still_s = static_cast<double>(t_ns - run_t0_) * 1e-9;
    if (moved_since_accept_) status_.phase = GuidedPhase::kHold;
    if (moved_since_accept_ && !run_reported_ && status_.still_s >= opt_.hold_s) {
      run_reported_ = true;
      try_accept(run_sum_ / static_cast<double>(run_n_), run_first_, centre);
      moved_since_accept_ = false;  // accepted or not: the user must move to a new attitude next
      if (status_.phase != GuidedPhase::kDone) status_.phase = GuidedPhase::kMove;
    } else if (run_reported_ && !intervals_.empty() && intervals_.back().last + 1 == centre) {
      intervals_.back().last = centre;  // the accepted pose goes on while the IMU stays still
    }
  }
  set_instruction();
  const bool c = changed_ || !events_.empty();
  changed_ = false;
  return c;
}

}  // namespace imurt::guided_capture
