// Multi-pose calibration: uncertainty and observability at a solution.
#include "multi_pose_uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace imurt::methods::detail {

namespace {

std::string rank_deficient(const Uncertainty& u) {
  return fmt("the covariance is rank deficient (condition number %.3g): ", u.condition) +
         "the poses do not determine " + u.weakest;
}

}  // namespace

bool conditioning(ceres::Problem& problem, const std::vector<std::string>& names, Uncertainty& u) {
  ceres::CRSMatrix crs;
  double cost = 0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  if (!J.allFinite()) {
    u.why = "the Jacobian holds non-finite values (check the input for NaN/inf)";
    return false;
  }
  Eigen::VectorXd cn = J.colwise().norm();
  for (int j = 0; j < cn.size(); ++j)
    if (!(cn(j) > 0)) {
      u.why = "parameter " + names[static_cast<std::size_t>(j)] +
              " has no effect on any residual: it is unobservable from these poses";
      u.weakest = names[static_cast<std::size_t>(j)];
      return false;
    }
  const Eigen::MatrixXd Js = J * cn.cwiseInverse().asDiagonal();
  SvdX svd(Js, Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  u.condition = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  {
    const Eigen::VectorXd v = svd.matrixV().col(sv.size() - 1);
    std::vector<int> idx(static_cast<std::size_t>(v.size()));
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return std::abs(v(a)) > std::abs(v(b)); });
    for (int k = 0; k < 3 && k < v.size(); ++k) {
      const int j = idx[static_cast<std::size_t>(k)];
      if (std::abs(v(j)) < 0.2) break;
      if (k) u.weakest += ' ';
      u.weakest += v(j) > 0 ? '+' : '-';
      u.weakest += names[static_cast<std::size_t>(j)];
    }
  }
  if (u.condition > 1e7) {  // the covariance would be rank deficient: say why instead of asking Ceres
    u.why =
        fmt("the poses leave a parameter combination undetermined (condition number %.3g): ", u.condition) + u.weakest;
    return false;
  }
  return true;
}

Uncertainty uncertainty(ceres::Problem& problem, double* x, const Scaling& sc, double sigma2,
                        const char* const* names) {
  Uncertainty u;
  if (!conditioning(problem, std::vector<std::string>(names, names + 9), u)) return u;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks{{x, x}};
  if (!cov.Compute(blocks, &problem)) {
    u.why = rank_deficient(u);
    return u;
  }
  Mat9 cx;
  cov.GetCovarianceBlock(x, x, cx.data());  // symmetric: storage order irrelevant
  u.cov = sigma2 * sc.s.asDiagonal() * cx * sc.s.asDiagonal();
  return with_standard_deviations(u);
}

Uncertainty with_standard_deviations(Uncertainty& u) {
  for (int i = 0; i < 9; ++i) u.std(i) = std::sqrt(std::max(0.0, u.cov(i, i)));
  if (!u.std.allFinite()) {
    u.why = "the covariance is not finite";
    return u;
  }
  u.ok = true;
  return u;
}

bool block_covariance(ceres::Problem& problem, const std::vector<const double*>& blocks, Eigen::Index n,
                      Eigen::MatrixXd& C, Uncertainty& u) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t a = 0; a < blocks.size(); ++a)
    for (std::size_t b = a; b < blocks.size(); ++b) pairs.emplace_back(blocks[a], blocks[b]);
  if (!cov.Compute(pairs, &problem)) {
    u.why = rank_deficient(u);
    return false;
  }
  C.resize(n, n);
  cov.GetCovarianceMatrix(blocks, C.data());  // symmetric: storage order irrelevant
  return true;
}

}  // namespace imurt::methods::detail
