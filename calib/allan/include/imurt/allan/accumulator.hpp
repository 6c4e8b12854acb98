// Streaming overlapping Allan variance of rate data, six axes at once, memory bounded independently of record length.
//
// Axes: 0..2 = gyroscope x, y, z; 3..5 = accelerometer x, y, z (any rate-like quantity works, units as fed).
// Phase in sample units: S[n] = sum_{i<n} (y_i - y_0)  (y_0 = first sample, removed for precision; AVAR ignores it).
// Overlapping AVAR for a cluster of M samples (tau = M dt):
//   AVAR(M) = sum_n (S[n+2M] - 2 S[n+M] + S[n])^2 / (2 M^2 * terms)            [units of y^2]
// Octave cascade: level L keeps the phase decimated by 2^L (S at every 2^L-th sample, which is exactly the phase of
// the rate averaged over 2^L samples) in a ring of 2 m_max + 1 values. Level 0 serves clusters M <= m0 exactly (every
// overlapping term). A cluster M > m0 is served by the level L with m0/2 < M / 2^L <= m0 and then uses every 2^L-th
// overlapping term (term spacing <= 2 tau / m0): unbiased, slightly fewer terms; its EDF is that of an overlapping
// estimator on the decimated series (N / 2^L phase points, cluster M / 2^L), which the curve code uses.
// Cost: O(grid points at level 0) + O(1) amortised per sample; memory O(levels * m0). No allocation after
// construction. Not thread-safe: one thread feeds it (see online.hpp for the threaded form).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "imurt/core/expected.hpp"

namespace imurt::allan {

inline constexpr int kAxes = 6;  ///< 0..2 gyro x,y,z; 3..5 acc x,y,z
using AxisArray = std::array<double, kAxes>;

/// The tau grid and cascade layout.
struct GridConfig {
  int points_per_decade = 10;  ///< log-spaced cluster sizes M = round(10^(k / points_per_decade)), deduplicated
  int m0 = 64;                 ///< largest cluster served exactly at level 0; also the ring length scale per level
  int max_levels = 34;         ///< cascade depth: clusters up to m0 * 2^(max_levels-1) samples (years at 1 kHz)
};

/// The ranges AllanAccumulator supports: points_per_decade 1..1000, m0 4..2^20, max_levels 1..40. The error names
/// the field, its value and the range. A grid built from user input is checked here (or at its flag) before it
/// reaches the accumulator, whose constructor takes a valid grid as a precondition.
[[nodiscard]] Status check_grid(const GridConfig& cfg);

/// Raw sums for one cluster size: everything needed to form AVAR, its EDF and the cluster count.
struct TauSums {
  std::uint64_t m = 0;        ///< cluster size in samples actually used (= m_level << level)
  std::uint32_t level = 0;    ///< cascade level L (phase decimated by 2^L)
  std::uint32_t m_level = 0;  ///< cluster size in level-L samples
  std::uint64_t terms = 0;    ///< overlapping second differences summed so far
  AxisArray sum{};            ///< sum of squared second differences of S (sample units), per axis
};

/// A consistent copy of the accumulator's state; sized once (capacity reserved), then refilled without allocation.
struct AllanSums {
  std::uint64_t samples = 0;  ///< rate samples fed
  std::vector<TauSums> taus;  ///< grid order (increasing m)
};

class AllanAccumulator {
 public:
  /// Allocates the grid and rings. cfg must pass check_grid() (asserted in debug builds; a release build clamps each
  /// field into its range, so a bad grid never divides by zero or loops, and config() is the grid in use).
  explicit AllanAccumulator(const GridConfig& cfg = {});

  /// Adds one rate sample per axis. Real-time safe: no allocation, no locks, no exceptions; O(1) amortised.
  void add(const AxisArray& y) noexcept;
  /// Forgets every sample (keeps the memory).
  void reset() noexcept;

  [[nodiscard]] std::uint64_t samples() const noexcept { return n_; }
  [[nodiscard]] const GridConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] std::size_t grid_size() const noexcept { return taus_.size(); }
  /// Phase points seen by level L (= floor(samples / 2^L) + 1).
  [[nodiscard]] std::uint64_t level_points(std::uint32_t level) const noexcept { return (n_ >> level) + 1; }
  /// Bytes of state (rings + grid), for reports.
  [[nodiscard]] std::size_t memory_bytes() const noexcept;

  /// Copies the sums into out. Allocates only when out has never been sized (reserve() it once beforehand to keep
  /// a periodic snapshot allocation-free).
  void copy_sums(AllanSums& out) const;
  /// Sizes out so that copy_sums never allocates.
  void reserve(AllanSums& out) const;

 private:
  struct Slot {
    std::uint32_t m_level;
    std::uint64_t terms;
    AxisArray sum;
  };
  struct Level {
    std::uint32_t shift = 0;
    std::uint32_t mask = 0;           // ring length - 1 (power of two >= 2 m_max + 1)
    std::uint64_t count = 0;          // phase points pushed
    std::size_t first = 0, last = 0;  // slots [first, last) in taus_
    std::vector<AxisArray> ring;
  };
  void push(Level& lv) noexcept;

  GridConfig cfg_;
  std::vector<Slot> taus_;
  std::vector<std::uint64_t> m_of_;  // cluster size in samples per slot
  std::vector<std::uint32_t> level_of_;
  std::vector<Level> levels_;  // only levels that serve at least one slot, increasing shift
  AxisArray s_{};              // running phase S[n]
  AxisArray y0_{};
  std::uint64_t n_ = 0;
};

}  // namespace imurt::allan
