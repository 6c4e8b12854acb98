// Multi-pose calibration, private: uncertainty and observability at a solution (column-scaled Jacobian, its SVD,
// ceres::Covariance).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/SVD>
#include <string>
#include <vector>

#include "multi_pose_detail.hpp"
#include "multi_pose_residuals.hpp"

namespace imurt::methods::detail {

// Not JacobiSVD<MatrixXd> (default preconditioner): Ceres' dense-SVD covariance instantiates that one inside the
// (non-sanitized) system library, where Eigen allocates with plain malloc; under ASan Eigen's own aligned malloc is
// used instead, and one merged (ODR) definition then frees the other's memory once a covariance has > 16 parameters
// (the drifting acc bias). A type Ceres does not instantiate keeps the two apart.
using SvdX = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::HouseholderQRPreconditioner>;

/// Column-normalised SVD of the Jacobian of `problem` (columns: its parameter blocks in the order added) for the
/// condition number and the weakest direction; false with u.why when a column is zero or the condition > 1e7.
bool conditioning(ceres::Problem& problem, const std::vector<std::string>& names, Uncertainty& u);

/// Fills u.std from the diagonal of the first 9 parameters' covariance u.cov; ok unless a value is not finite.
Uncertainty with_standard_deviations(Uncertainty& u);

/// Jacobian of the scaled problem at x = 0 (p = solution): conditioning() for the condition number and the weakest
/// direction; ceres::Covariance (dense SVD) for cov(x), mapped back by s and scaled by sigma^2.
Uncertainty uncertainty(ceres::Problem& problem, double* x, const Scaling& sc, double sigma2, const char* const* names);

/// Covariance (ceres::Covariance, dense SVD) of the parameter blocks `blocks` of `problem` together, as one n x n
/// matrix; false, with u.why (u's condition number and weakest direction), when it is rank deficient.
bool block_covariance(ceres::Problem& problem, const std::vector<const double*>& blocks, Eigen::Index n,
                      Eigen::MatrixXd& C, Uncertainty& u);

}  // namespace imurt::methods::detail
