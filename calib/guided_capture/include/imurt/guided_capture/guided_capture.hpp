// Guided calibration capture: a pure state machine fed live accelerometer samples that says what the user should do
// next (hold still, rotate to a new attitude, place a face up) and detects static intervals as they happen.
// Static statistic: the one of calib/methods (imu_tk's): norm of the per-axis unbiased variance over a centred
// window of `window` samples; live, the centre lags the newest sample by window/2 samples. Threshold = k * the
// norm of the per-axis variance over the initial rest (calibration-notes.md section 3).
// Units: acc in any consistent unit (the session gives m/s^2); time in ns. Not real-time code: call it from the
// capture's control thread (allocates a little per accepted pose; O(window) per sample).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "imurt/core/types.hpp"

namespace imurt::guided_capture {

enum class GuidedMethod { kSixFace, kMultiPose };

struct GuidedCaptureOptions {
  GuidedMethod method = GuidedMethod::kMultiPose;
  double init_static_s = 50.0;       ///< initial rest (imu_tk protocol: ~50 s; it also sets the noise threshold)
  double hold_s = 2.0;               ///< still time needed per pose / face: the span of samples covered by still
                                     ///< windows, so at least the window length
  int poses = 40;                    ///< multi-pose: attitudes wanted after the initial rest (36-50)
  int window = 101;                  ///< detector window, samples (forced odd, >= 11)
  double k = 4.0;                    ///< threshold multiplier on the initial-rest variance norm
  double min_pose_angle_deg = 10.0;  ///< multi-pose: a pose closer than this to an earlier one is not counted
  double max_face_tilt_deg = 20.0;   ///< six-face: the up axis must be within this of vertical
};

enum class GuidedPhase { kInitialRest, kMove, kHold, kDone };

/// What the capture looks like now; `instruction` is the line to show the user.
struct GuidedStatus {
  GuidedPhase phase = GuidedPhase::kInitialRest;
  std::string instruction;  ///< e.g. "Rotate to a new attitude and hold still: 12 of ~40 done"
  int done = 0;             ///< poses (multi-pose, not counting the initial rest) or faces captured
  int target = 0;           ///< poses wanted / 6 faces
  bool is_static = false;   ///< the window statistic is below the threshold (false before it is known)
  double statistic = 0;     ///< current window statistic (acc unit^2)
  double threshold = 0;     ///< 0 until the initial rest is over
  double still_s = 0;       ///< current still run (or rest) duration, s
  double needed_s = 0;      ///< still time needed for the current step
  int restarts = 0;         ///< initial rests restarted because the IMU moved
};

/// A captured static interval (sample indices are those of feed() calls, 0-based).
struct GuidedInterval {
  std::uint64_t first = 0, last = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::string label;  ///< "rest", "pose 3", "+X up", ...
};

class GuidedCapture {
 public:
  explicit GuidedCapture(const GuidedCaptureOptions& opt);

  /// Feeds the next sample. Returns true when the instruction changed (or an event line is pending).
  bool feed(Nanoseconds t_ns, const Eigen::Vector3d& acc);

  [[nodiscard]] const GuidedStatus& status() const noexcept { return status_; }
  [[nodiscard]] bool done() const noexcept { return status_.phase == GuidedPhase::kDone; }
  /// One-line events since the last call ("pose 3 accepted", "too similar to pose 2 (4 deg)..."); clears them.
  std::vector<std::string> take_events();
  [[nodiscard]] const std::vector<GuidedInterval>& intervals() const noexcept { return intervals_; }
  /// Six-face: which faces are captured, in the order +X, -X, +Y, -Y, +Z, -Z.
  [[nodiscard]] const std::array<bool, 6>& faces() const noexcept { return faces_; }

  static const char* face_name(int face) noexcept;  ///< "+X" ... "-Z"

 private:
  void set_instruction();
  bool try_accept(const Eigen::Vector3d& mean, std::uint64_t first, std::uint64_t last);

  GuidedCaptureOptions opt_;
  GuidedStatus status_;
  int h_ = 50;
  std::vector<Eigen::Vector3d> ring_;  // last `window` samples
  std::vector<Nanoseconds> ring_t_;
  std::uint64_t n_ = 0;  // samples fed
  bool changed_ = true;
  std::vector<std::string> events_;
  std::vector<GuidedInterval> intervals_;
  std::array<bool, 6> faces_{};
  // initial rest accumulation (Welford) and the window statistics seen during it
  std::uint64_t rest_first_ = 0, rest_n_ = 0;
  Nanoseconds rest_t0_ = 0;
  Eigen::Vector3d rest_mean_ = Eigen::Vector3d::Zero(), rest_m2_ = Eigen::Vector3d::Zero();
  std::vector<double> rest_stats_;
  // current still run (centre samples)
  bool in_run_ = false;
  bool moved_since_accept_ = false;
  bool run_reported_ = false;
  std::uint64_t run_first_ = 0;
  Nanoseconds run_t0_ = 0;
  Eigen::Vector3d run_sum_ = Eigen::Vector3d::Zero();
  std::uint64_t run_n_ = 0;
};

}  // namespace imurt::guided_capture
