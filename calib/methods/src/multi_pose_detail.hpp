// Multi-pose calibration, private: the parameter vectors of the two triads, the solver options and the summary of a
// solve, the uncertainty at a solution and the TriadFit filled from it, message formatting.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "imurt/methods/multi_pose.hpp"

namespace imurt::methods::detail {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

inline constexpr const char* kAccNames[9] = {"a_yz", "a_zy", "a_zx", "s_x", "s_y", "s_z", "b_x", "b_y", "b_z"};
inline constexpr const char* kGyrNames[9] = {"g_yz", "g_zy", "g_zx", "g_xz", "g_xy", "g_yx", "s_x", "s_y", "s_z"};

/// snprintf of up to four doubles into a string.
std::string fmt(const char* f, double a = 0, double b = 0, double c = 0, double d = 0);
/// Upper median (element size/2 after sorting); 0 for an empty vector.
double median(std::vector<double> v);
/// Comma-separated indices.
std::string interval_list(const std::vector<std::size_t>& idx);

/// Parameter vectors in imu_tk's order. acc: 3 misalignments, K, b; gyro: 6 misalignments, K (b kept apart).
Vec9 acc_params(const corrector::TriadModel& m);
corrector::TriadModel acc_model(const Vec9& p);
Vec9 gyr_params(const corrector::TriadModel& m);
corrector::TriadModel gyr_model(const Vec9& p, const Eigen::Vector3d& b);
/// Std devs of a parameter vector in the places of the model they belong to (gyro: b left at zero).
calib_file::TriadStd acc_std(const Vec9& sd);
calib_file::TriadStd gyr_std(const Vec9& sd);

/// Levenberg-Marquardt options of every solve (dense QR as imu_tk, silent, one thread).
ceres::Solver::Options solver_options(int max_iterations);

/// A solution and how the solver got there.
struct SolveSummary {
  bool ok = false;
  Vec9 p = Vec9::Zero();
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  std::string termination;
  bool converged = false;  ///< Ceres reached its convergence tolerance (not the iteration limit)
};
/// Copies costs, iteration count and message from Ceres' summary (ok and p are the caller's).
void take_summary(const ceres::Solver::Summary& sum, SolveSummary& s);

/// Uncertainty and observability at a solution.
struct Uncertainty {
  bool ok = false;
  Vec9 std = Vec9::Zero();
  Mat9 cov = Mat9::Zero();   // of p (unscaled)
  Eigen::MatrixXd cov_full;  // drifting acc bias: of (p with b shifting every knot, knots 1..m alone), unscaled
  double condition = std::numeric_limits<double>::infinity();
  std::string weakest;
  std::string why;
};

/// Fills a triad's fit from its solution: model, solver summary, rejected items, condition number and weakest
/// direction, and the std devs when u.ok (std_of maps u.std into the model's places). Residuals are the caller's.
void fill_fit(TriadFit& fit, const corrector::TriadModel& model, const SolveSummary& s,
              const std::vector<std::size_t>& rejected, const Uncertainty& u,
              calib_file::TriadStd (*std_of)(const Vec9&));

}  // namespace imurt::methods::detail
