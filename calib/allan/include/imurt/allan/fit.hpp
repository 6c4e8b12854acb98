// Noise-term fit of an Allan curve (IEEE Std 952 model, continuous-time parameters, units of the rate y):
//   AVAR(tau) = 3 Q^2 / tau^2 + N^2 / tau + (2 ln2 / pi) B^2 + K^2 tau / 3 + R^2 tau^2 / 2
//   Q quantisation [y s], N white noise density [y/sqrt(Hz)] (= ADEV of the -1/2 line at 1 s),
//   B bias instability [y] (plateau ADEV / 0.664), K random walk [y/s/sqrt(Hz)] (= ADEV of the +1/2 line at 3 s),
//   R rate ramp [y/s].
// Method (docs/allan.md): (1) weighted non-negative least squares over all points with weights 1 / var(AVAR_i),
// var = 2 model_i^2 / edf_i, iterated with the EDF of the noise type the model gives at each tau; the term set is
// chosen by enumeration of subsets with a penalty per term (a term must earn its place); (2) each term is then
// re-estimated only over the taus where it is the largest contributor, other terms subtracted, points weighted by
// edf_i * frac_i^2; (3) its interval is the chi-square interval of the single most informative point of that range
// (edf_eff = max edf_i frac_i^2): conservative, since neighbouring overlapping points are strongly correlated.
// A term that dominates nowhere is "not present" (K: "not determinable", with a 97.5% upper bound).
#pragma once

#include <array>
#include <string>

#include "imurt/allan/curve.hpp"

namespace imurt::allan {

enum Term : int { kTermQ = 0, kTermN = 1, kTermB = 2, kTermK = 3, kTermR = 4, kTerms = 5 };
const char* term_name(Term t) noexcept;  ///< "Q", "N", "B", "K", "R"

struct FitConfig {
  double confidence = 0.95;
  double fit_tau_min = 0.0;    ///< s: ignore shorter taus (e.g. anti-alias filter region of a real sensor)
  double term_penalty = 10.0;  ///< weighted-misfit reduction a term (Q, N, B, K) must bring to be kept
  /// Same for the rate ramp R: a bias random walk over a finite record often looks like a ramp at the largest taus
  /// (whose points are strongly correlated), so R needs much stronger evidence than K.
  double ramp_penalty = 50.0;
  double min_edf = 3.0;  ///< edf_eff below this: the term is reported "not determinable"
};

struct ParamEstimate {
  bool present = false;              ///< the term is the largest contributor somewhere on the curve
  bool determinable = false;         ///< present with edf_eff >= min_edf: value/lo/hi are meaningful
  double value = 0, lo = 0, hi = 0;  ///< parameter and its interval (FitConfig::confidence)
  double edf = 0;                    ///< edf_eff of the interval
  double tau_lo = 0, tau_hi = 0;     ///< s: range where the term dominates
  double upper = 0;                  ///< when not determinable: one-sided upper bound (K, B), 0 if none
  std::string note;                  ///< why not determinable / what limited it
};

struct AxisFit {
  std::array<double, kTerms> coef{};  ///< AVAR coefficients c_j of tau^p_j, p = (-2, -1, 0, 1, 2)
  std::array<ParamEstimate, kTerms> p{};
  [[nodiscard]] double model_avar(double tau) const noexcept;
  [[nodiscard]] double term_avar(Term t, double tau) const noexcept;
};

/// Fits one axis; refines that axis's EDF and intervals in the curve from the fitted model.
AxisFit fit_axis(AllanCurve& curve, int axis, const FitConfig& cfg = {});

/// Parameter from AVAR coefficient and back (Q = sqrt(c/3), N = sqrt(c), B = sqrt(c pi / (2 ln 2)), K = sqrt(3c),
/// R = sqrt(2c)).
double param_from_coef(Term t, double c) noexcept;
double coef_from_param(Term t, double v) noexcept;

/// Triad summary ("combined"): RMS over the axes of a parameter (coefficients averaged), edf by Satterthwaite.
ParamEstimate combine(const std::array<const ParamEstimate*, 3>& axes, Term t, double confidence);

}  // namespace imurt::allan
