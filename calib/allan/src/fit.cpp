#include "imurt/allan/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "imurt/text/format.hpp"

namespace imurt::allan {

namespace {

constexpr std::array<int, kTerms> kPow{-2, -1, 0, 1, 2};
constexpr double kFlickerCoef = 2.0 * 0.69314718055994530942 / 3.14159265358979323846;  // (2 ln 2 / pi)

double basis(int j, double tau) noexcept {
  switch (kPow[j]) {
    case -2:
      return 1.0 / (tau * tau);
    case -1:
      return 1.0 / tau;
    case 0:
      return 1.0;
    case 1:
      return tau;
    default:
      return tau * tau;
  }
}

struct Solution {
  std::array<double, kTerms> c{};
  double chi2 = std::numeric_limits<double>::infinity();
  bool ok = false;
};

// Fit of the terms in mask in the log domain: minimise sum_i edf_i/2 (ln model_i - ln a_i - 1/edf_i)^2 over
// theta_j = ln c_j (c_j > 0 by construction). ln(chi2_v / v) has variance ~2/v whatever the level, so no point's
// weight depends on the model (a linear fit weighted by 1/model^2 lets an overshooting model discount the points it
// misses); + 1/edf removes the first-order bias E[ln(chi2_v / v)] ~ -1/v. Levenberg-Marquardt, at most 5 unknowns.
Solution solve_subset(unsigned mask, const std::vector<double>& tau, const std::vector<double>& a,
                      const std::vector<double>& edf) {
  Solution s;
  std::array<int, kTerms> cols{};
  int k = 0;
  for (int j = 0; j < kTerms; ++j)
    if (mask & (1u << j)) cols[k++] = j;
  const auto n = static_cast<Eigen::Index>(tau.size());
  if (n < k + 1) return s;
  // Start: each term at half the lowest data/basis ratio (below the curve everywhere).
  Eigen::VectorXd th(k);
  for (int c = 0; c < k; ++c) {
    double lo = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < n; ++i) lo = std::min(lo, a[i] / basis(cols[c], tau[i]));
    th(c) = std::log(0.5 * lo);
  }
  auto residuals = [&](const Eigen::VectorXd& t, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    r.resize(n);
    if (J) J->resize(n, k);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double sw = std::sqrt(edf[i] / 2.0);
      double m = 0;
      std::array<double, kTerms> tv{};
      for (int c = 0; c < k; ++c) {
        tv[c] = std::exp(t(c)) * basis(cols[c], tau[i]);
        m += tv[c];
      }
      r(i) = sw * (std::log(m) - std::log(a[i]) - 1.0 / edf[i]);
      if (J)
        for (int c = 0; c < k; ++c) (*J)(i, c) = sw * tv[c] / m;
    }
    return r.squaredNorm();
  };
  Eigen::VectorXd r, rn;
  Eigen::MatrixXd J;
  double cost = residuals(th, r, &J);
  double lambda = 1e-3;
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::MatrixXd Hd = H;
    for (int c = 0; c < k; ++c) Hd(c, c) += lambda * (H(c, c) + 1e-12);
    const Eigen::VectorXd step = Hd.ldlt().solve(-g);
    Eigen::VectorXd tn = th + step.cwiseMax(-10.0).cwiseMin(10.0);
    const double cn = residuals(tn, rn, nullptr);
    if (std::isfinite(cn) && cn < cost) {
      const bool converged = cost - cn < 1e-7 * (1.0 + cost);
      th = tn;
      cost = residuals(th, r, &J);
      lambda = std::max(lambda * 0.3, 1e-12);
      if (converged) break;
    } else {
      lambda *= 10;
      if (lambda > 1e12) break;
    }
  }
  // A term pushed to nothing (>12 decades below the curve everywhere) means the subset is not a real alternative.
  for (int c = 0; c < k; ++c) {
    const double v = std::exp(th(c));
    if (!(v > 0) || !std::isfinite(v)) return s;
    double rel = 0;
    for (Eigen::Index i = 0; i < n; ++i) rel = std::max(rel, v * basis(cols[c], tau[i]) / a[i]);
    if (rel < 1e-12) return s;
    s.c[cols[c]] = v;
  }
  s.chi2 = cost;
  s.ok = true;
  return s;
}

std::vector<NoiseAlpha> alphas_from_model(const AxisFit& f, const AllanCurve& curve) {
  std::vector<NoiseAlpha> al(curve.points.size(), NoiseAlpha::kWhiteFM);
  for (std::size_t i = 0; i < curve.points.size(); ++i) {
    const double tau = curve.points[i].tau;
    double num = 0, den = 0;
    for (int j = 0; j < kTerms; ++j) {
      const double t = f.term_avar(static_cast<Term>(j), tau);
      num += kPow[j] * t;
      den += t;
    }
    if (den > 0) al[i] = alpha_from_avar_slope(num / den);
  }
  return al;
}

}  // namespace

const char* term_name(Term t) noexcept {
  static constexpr const char* kNames[] = {"Q", "N", "B", "K", "R"};
  return kNames[t];
}

double param_from_coef(Term t, double c) noexcept {
  if (c <= 0) return 0;
  switch (t) {
    case kTermQ:
      return std::sqrt(c / 3.0);
    case kTermN:
      return std::sqrt(c);
    case kTermB:
      return std::sqrt(c / kFlickerCoef);
    case kTermK:
      return std::sqrt(3.0 * c);
    default:
      return std::sqrt(2.0 * c);
  }
}

double coef_from_param(Term t, double v) noexcept {
  switch (t) {
    case kTermQ:
      return 3.0 * v * v;
    case kTermN:
      return v * v;
    case kTermB:
      return kFlickerCoef * v * v;
    case kTermK:
      return v * v / 3.0;
    default:
      return v * v / 2.0;
  }
}

double AxisFit::term_avar(Term t, double tau) const noexcept {
  return coef[t] * basis(t, tau);
}

double AxisFit::model_avar(double tau) const noexcept {
  double s = 0;
  for (int j = 0; j < kTerms; ++j) s += term_avar(static_cast<Term>(j), tau);
  return s;
}

AxisFit fit_axis(AllanCurve& curve, int ax, const FitConfig& cfg) {
  AxisFit f;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < curve.points.size(); ++i)
    if (curve.points[i].tau >= cfg.fit_tau_min && curve.points[i].avar[ax] > 0) idx.push_back(i);
  if (idx.size() < 3) {
    for (auto& p : f.p) p.note = "fewer than 3 usable Allan points: record too short";
    return f;
  }
  std::vector<double> tau(idx.size()), a(idx.size()), w(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    tau[k] = curve.points[idx[k]].tau;
    a[k] = curve.points[idx[k]].avar[ax];
  }
  // (1) Log-domain fit for every subset of terms, EDF from the model's noise type at each tau, iterated.
  for (int iter = 0; iter < 3; ++iter) {
    for (std::size_t k = 0; k < idx.size(); ++k) w[k] = curve.points[idx[k]].edf[ax];
    Solution best;
    double best_score = std::numeric_limits<double>::infinity();
    for (unsigned mask = 1; mask < (1u << kTerms); ++mask) {
      const Solution s = solve_subset(mask, tau, a, w);
      if (!s.ok) continue;
      const double score = s.chi2 + cfg.term_penalty * std::popcount(mask & ~(1u << kTermR)) +
                           ((mask & (1u << kTermR)) ? cfg.ramp_penalty : 0.0);
      if (score < best_score) {
        best_score = score;
        best = s;
      }
    }
    if (!best.ok) break;
    f.coef = best.c;
    set_noise_types(curve, ax, alphas_from_model(f, curve));
  }
  // (2) Per term: dominance range, re-estimate there, (3) interval from the most informative point.
  const AxisFit global = f;
  for (int j = 0; j < kTerms; ++j) {
    ParamEstimate& pe = f.p[j];
    const Term t = static_cast<Term>(j);
    if (global.coef[j] <= 0) {
      pe.note = "term not supported by the data (not in the fitted model)";
      continue;
    }
    double num = 0, den = 0, edf_eff = 0;
    bool any = false;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      int dom = 0;
      for (int q = 1; q < kTerms; ++q)
        if (global.term_avar(static_cast<Term>(q), tau[k]) > global.term_avar(static_cast<Term>(dom), tau[k])) dom = q;
      if (dom != j) continue;
      const double tj = global.term_avar(t, tau[k]);
      const double mk = global.model_avar(tau[k]);
      const double frac = tj / mk;
      const double u = curve.points[idx[k]].edf[ax] * frac * frac;
      const double cj = (a[k] - (mk - tj)) / basis(j, tau[k]);
      num += u * cj;
      den += u;
      edf_eff = std::max(edf_eff, u);
      if (!any) pe.tau_lo = tau[k];
      pe.tau_hi = tau[k];
      any = true;
    }
    if (!any) {
      pe.note = "never the largest term at any tau";
      continue;
    }
    double c = num / den;
    if (!(c > 0)) c = global.coef[j];
    f.coef[j] = c;
    pe.present = true;
    pe.edf = edf_eff;
    pe.value = param_from_coef(t, c);
    const ConfidenceInterval iv = chi2_interval(c, std::max(edf_eff, 0.5), cfg.confidence);
    pe.lo = param_from_coef(t, iv.lo);
    pe.hi = param_from_coef(t, iv.hi);
    pe.determinable = edf_eff >= cfg.min_edf;
    if (!pe.determinable)
      pe.note =
          text::format("dominates only at tau %.3g..%.3g s with %.2g equivalent degrees of freedom: record too short",
                       pe.tau_lo, pe.tau_hi, edf_eff);
  }
  set_noise_types(curve, ax, alphas_from_model(f, curve));
  // Upper bounds where a slow term could not be determined: the largest tau bounds K, the lowest point bounds B.
  const AllanPoint& last = curve.points[idx.back()];
  const double one_sided = 1.0 - (1.0 - cfg.confidence) / 2.0;
  ParamEstimate& k = f.p[kTermK];
  if (!k.determinable) {
    k.upper = std::sqrt(3.0 * last.hi[ax] / last.tau);
    k.note = text::format(
        "K not determinable: the random walk does not dominate with enough degrees of freedom up to tau = %.4g s "
        "(record %.4g s); record several hours. Upper bound (%.1f%%): see 'upper'",
        last.tau, static_cast<double>(curve.samples) * curve.dt, one_sided * 100.0);
  }
  // Any other term present but not determinable (N on a record of a few seconds): its interval's upper end bounds
  // it, so that every output can say "not determinable" with a bound and never write a 0 (rule 7).
  for (const Term t : {kTermQ, kTermN, kTermR}) {
    ParamEstimate& pe = f.p[t];
    if (pe.present && !pe.determinable && pe.upper == 0) pe.upper = pe.hi;
  }
  ParamEstimate& b = f.p[kTermB];
  if (!b.determinable) {
    double lowest = std::numeric_limits<double>::infinity();
    for (const std::size_t i : idx) lowest = std::min(lowest, curve.points[i].hi[ax]);
    b.upper = std::sqrt(lowest / kFlickerCoef);
    if (!b.present) b.note = "no flat (bias instability) region: B below the curve minimum; 'upper' bounds it";
  }
  return f;
}

ParamEstimate combine(const std::array<const ParamEstimate*, 3>& axes, Term t, double confidence) {
  ParamEstimate r;
  double csum = 0, vsum = 0, usum = 0;
  bool all = true, any_present = false;
  for (const ParamEstimate* p : axes) {
    all = all && p->determinable;
    any_present = any_present || p->present;
    const double c = coef_from_param(t, p->value);
    csum += c;
    if (p->edf > 0) vsum += c * c / p->edf;
    usum += coef_from_param(t, p->determinable ? p->hi : p->upper);
  }
  r.present = any_present;
  r.determinable = all;
  if (all && csum > 0 && vsum > 0) {
    const double c = csum / 3.0;
    r.edf = csum * csum / vsum;
    r.value = param_from_coef(t, c);
    const ConfidenceInterval iv = chi2_interval(c, r.edf, confidence);
    r.lo = param_from_coef(t, iv.lo);
    r.hi = param_from_coef(t, iv.hi);
    r.tau_lo = std::min({axes[0]->tau_lo, axes[1]->tau_lo, axes[2]->tau_lo});
    r.tau_hi = std::max({axes[0]->tau_hi, axes[1]->tau_hi, axes[2]->tau_hi});
  } else {
    r.determinable = false;
    r.upper = param_from_coef(t, usum / 3.0);
    r.note = "not determinable on every axis";
  }
  return r;
}

}  // namespace imurt::allan
