// Multi-pose calibration, private: outlier rejection, one routine for both triads (acc: poses, gyro: rotations
// between consecutive poses).
#pragma once

#include <cstddef>
#include <vector>

namespace imurt::methods::detail {

/// A solved problem whose items (poses, pose pairs) can be dropped and the problem re-solved.
class OutlierProblem {
 public:
  virtual ~OutlierProblem() = default;
  /// Items in the problem.
  [[nodiscard]] virtual std::size_t size() const = 0;
  /// |residual| of each item at the current solution.
  [[nodiscard]] virtual std::vector<double> abs_residuals() const = 0;
  /// Robust sigma of the residuals from the median of abs_residuals().
  [[nodiscard]] virtual double robust_sigma(double median_abs) const = 0;
  /// A robust sigma at or below this is exact data: nothing to reject.
  [[nodiscard]] virtual double exact_floor() const = 0;
  /// Id reported for item i (its pose, or its pair's first pose).
  [[nodiscard]] virtual std::size_t id(std::size_t i) const = 0;
  /// Drops the items idx (ascending).
  virtual void remove(const std::vector<std::size_t>& idx) = 0;
  /// Re-solves from the current solution; false (current solution kept) when the solve fails.
  virtual bool resolve() = 0;
};

/// The limits of the rejection.
struct OutlierRule {
  double sigma = 5.0;         // reject items beyond this many robust sigmas
  std::size_t max_total = 0;  // never reject more than this over all rounds
  std::size_t min_kept = 0;   // stop before fewer items than this would remain
  int rounds = 3;
};

/// Indices to reject: |z| > k * robust sigma, largest first, at most max_count; ascending.
std::vector<std::size_t> outliers(const std::vector<double>& z_abs, double robust_sigma, double k,
                                  std::size_t max_count);

/// Rounds of: items beyond rule.sigma robust sigmas at the current solution are dropped and the problem re-solved
/// from it; stops when none is beyond, the data are exact, too few would remain or the re-solve fails. Returns
/// the ids of the dropped items, sorted.
std::vector<std::size_t> reject_outliers(OutlierProblem& problem, const OutlierRule& rule);

/// Erases the elements at the ascending indices idx.
template <typename T>
void erase_indices(std::vector<T>& v, const std::vector<std::size_t>& idx) {
  std::vector<T> kept;
  for (std::size_t i = 0, o = 0; i < v.size(); ++i) {
    if (o < idx.size() && idx[o] == i) {
      ++o;
      continue;
    }
    kept.push_back(v[i]);
  }
  v = kept;
}

}  // namespace imurt::methods::detail
