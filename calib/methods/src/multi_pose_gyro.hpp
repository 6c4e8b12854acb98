// Multi-pose calibration, private: the gyroscope stage. T full, K; bias = mean over the initial static interval;
// residual R^T u_i - u_{i+1} with R the RK4-integrated rotation between static poses i and i+1 and u their
// gravity directions from the calibrated accelerometer; outlier rotations rejected; uncertainty including that of
// the accelerometer (which moves the directions).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "multi_pose_acc.hpp"

namespace imurt::methods::detail {

/// What the gyroscope stage reads.
struct GyroStage {
  const std::vector<double>& t;
  const std::vector<Eigen::Vector3d>& acc;
  const std::vector<Eigen::Vector3d>& gyr;
  const MultiPoseOptions& opt;
  const AccFit& acc_fit;  // the chosen accelerometer fit (its intervals are the poses)
  const AccPoses& poses;  // the poses' mean times and gravity directions
};

/// Fits the gyroscope into res.gyr (with warnings and notes); fails when it cannot be determined.
[[nodiscard]] Status gyro_stage(const GyroStage& cx, MultiPoseResult& res);

}  // namespace imurt::methods::detail
