// Multi-pose calibration: outlier rejection.
#include "multi_pose_outliers.hpp"

#include <algorithm>

#include "multi_pose_detail.hpp"

namespace imurt::methods::detail {

std::vector<std::size_t> outliers(const std::vector<double>& z_abs, double robust_sigma, double k,
                                  std::size_t max_count) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < z_abs.size(); ++i)
    if (z_abs[i] > k * robust_sigma) idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return z_abs[a] > z_abs[b]; });
  if (idx.size() > max_count) idx.resize(max_count);
  std::sort(idx.begin(), idx.end());
  return idx;
}

std::vector<std::size_t> reject_outliers(OutlierProblem& problem, const OutlierRule& rule) {
  std::vector<std::size_t> rejected;
  for (int round = 0; round < rule.rounds; ++round) {
    const std::vector<double> z = problem.abs_residuals();
    const double rs = problem.robust_sigma(median(z));
    if (!(rs > problem.exact_floor())) break;  // exact data: nothing to reject
    const std::size_t max_rej = rule.max_total > rejected.size() ? rule.max_total - rejected.size() : 0;
    const auto out = outliers(z, rs, rule.sigma, max_rej);
    if (out.empty() || problem.size() - out.size() < rule.min_kept) break;
    for (std::size_t i : out) rejected.push_back(problem.id(i));
    problem.remove(out);
    if (!problem.resolve()) break;
  }
  std::sort(rejected.begin(), rejected.end());
  return rejected;
}

}  // namespace imurt::methods::detail
