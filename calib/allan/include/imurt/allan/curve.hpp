// Allan deviation curve: points (tau, AVAR per axis), equivalent degrees of freedom and chi-square intervals.
// EDF: the standard approximations for the fully overlapping Allan variance of NIST SP 1065 (Riley 2008), Table 5
// (Howe, Allan & Barnes 1981), per power-law noise type alpha (S_y(f) ~ f^alpha):
//   alpha = +2 white PM (angle/velocity quantisation Q), 0 white FM (white rate noise N), -1 flicker FM (bias
//   instability B), -2 random-walk FM (bias random walk K); rate ramp R (alpha -4) uses the random-walk formula.
// N in those formulas is the number of phase points of the estimator, m its cluster size (for cascade levels: the
// decimated series, see accumulator.hpp). Interval on AVAR: [edf s^2 / chi2_{1-a/2}(edf), edf s^2 / chi2_{a/2}(edf)].
// Pure functions; thread-compatible.
#pragma once

#include <cstdint>
#include <vector>

#include "imurt/allan/accumulator.hpp"

namespace imurt::allan {

/// Power-law noise exponent alpha of S_y(f) ~ f^alpha (rate data y).
enum class NoiseAlpha : int { kWhitePM = 2, kFlickerPM = 1, kWhiteFM = 0, kFlickerFM = -1, kRandomWalkFM = -2 };

/// SP 1065 Table 5 EDF of the overlapping AVAR for n_phase phase points and cluster m (>= 1); at least 1.
double edf_overlapping(NoiseAlpha alpha, double n_phase, double m) noexcept;

/// Chi-square quantile (boost::math), edf may be fractional (> 0).
double chi2_quantile(double edf, double p);

/// Two-sided interval on a variance-like estimate s2 with edf degrees of freedom.
struct ConfidenceInterval {
  double lo = 0, hi = 0;
};
ConfidenceInterval chi2_interval(double s2, double edf, double confidence = 0.95);

struct AllanPoint {
  double tau = 0;                         ///< s
  std::uint64_t m = 0;                    ///< cluster size, samples
  std::uint64_t clusters = 0;             ///< overlapping terms (second differences) averaged
  std::uint32_t level = 0;                ///< cascade level (0 = exact)
  std::uint32_t m_level = 0;              ///< cluster in level samples (EDF input)
  std::uint64_t n_phase = 0;              ///< phase points of the estimator (EDF input)
  AxisArray avar{};                       ///< Allan variance, (unit of y)^2
  AxisArray edf{};                        ///< equivalent degrees of freedom
  AxisArray lo{}, hi{};                   ///< interval on AVAR at the curve's confidence
  std::array<NoiseAlpha, kAxes> alpha{};  ///< noise type the EDF was computed for
};

struct AllanCurve {
  double dt = 0;                   ///< sample interval, s
  std::uint64_t samples = 0;       ///< rate samples in the record
  double confidence = 0.95;        ///< of lo/hi
  std::vector<AllanPoint> points;  ///< increasing tau
};

/// Curve from streaming sums: points with clusters > 0 and tau <= max_tau_fraction * record length. EDF/interval
/// initialised from the local slope of each axis (set_noise_types() refines them from a fitted model).
AllanCurve make_curve(const AllanSums& sums, double dt, double max_tau_fraction = 0.1, double confidence = 0.95);

/// Exact fully overlapping AVAR from an in-memory record (O(N) per cluster size), for tests and small files.
/// Uses the cluster sizes ms (samples); EDF from the local slope as in make_curve.
AllanCurve exact_curve(const std::vector<AxisArray>& y, double dt, const std::vector<std::uint64_t>& ms,
                       double confidence = 0.95);

/// Sets alpha for one axis at every point and recomputes its EDF and interval.
void set_noise_types(AllanCurve& curve, int axis, const std::vector<NoiseAlpha>& alpha);
/// Alpha from a log-log slope mu of AVAR (mu = -2: white PM, -1: white FM, 0: flicker FM, >= +1: random walk).
NoiseAlpha alpha_from_avar_slope(double mu) noexcept;

}  // namespace imurt::allan
