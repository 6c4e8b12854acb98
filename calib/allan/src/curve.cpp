#include "imurt/allan/curve.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>

namespace imurt::allan {

double edf_overlapping(NoiseAlpha alpha, double n, double m) noexcept {
  m = std::max(m, 1.0);
  n = std::max(n, 2.0 * m + 1.0);
  double edf = 1.0;
  switch (alpha) {
    case NoiseAlpha::kWhitePM:
      edf = (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m));
      break;
    case NoiseAlpha::kFlickerPM: {
      const double a = std::log((n - 1.0) / (2.0 * m));
      const double b = std::log((2.0 * m + 1.0) * (n - 1.0) / 4.0);
      edf = (a > 0 && b > 0) ? std::exp(std::sqrt(a * b)) : 1.0;
      break;
    }
    case NoiseAlpha::kWhiteFM:
      edf = (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
      break;
    case NoiseAlpha::kFlickerFM:
      edf = (m <= 1.0) ? 2.0 * (n - 2.0) / (2.3 * n - 4.9) : 5.0 * n * n / (4.0 * m * (n + 3.0 * m));
      break;
    case NoiseAlpha::kRandomWalkFM:
      edf = (n - 2.0) / m * ((n - 1.0) * (n - 1.0) - 3.0 * m * (n - 1.0) + 4.0 * m * m) / ((n - 3.0) * (n - 3.0));
      break;
  }
  return std::isfinite(edf) ? std::max(edf, 1.0) : 1.0;
}

double chi2_quantile(double edf, double p) {
  boost::math::chi_squared_distribution<double> d(edf);
  return boost::math::quantile(d, p);
}

ConfidenceInterval chi2_interval(double s2, double edf, double confidence) {
  const double a = (1.0 - confidence) / 2.0;
  return {s2 * edf / chi2_quantile(edf, 1.0 - a), s2 * edf / chi2_quantile(edf, a)};
}

NoiseAlpha alpha_from_avar_slope(double mu) noexcept {
  if (mu <= -1.5) return NoiseAlpha::kWhitePM;
  if (mu <= -0.5) return NoiseAlpha::kWhiteFM;
  if (mu <= 0.5) return NoiseAlpha::kFlickerFM;
  return NoiseAlpha::kRandomWalkFM;
}

namespace {

void update_point(AllanPoint& p, int a, NoiseAlpha alpha, double confidence) {
  p.alpha[a] = alpha;
  p.edf[a] = std::min(edf_overlapping(alpha, static_cast<double>(p.n_phase), static_cast<double>(p.m_level)),
                      static_cast<double>(std::max<std::uint64_t>(p.clusters, 1)));
  const ConfidenceInterval iv = chi2_interval(p.avar[a], p.edf[a], confidence);
  p.lo[a] = iv.lo;
  p.hi[a] = iv.hi;
}

// Initial noise types from the measured slope (central difference over neighbours, smoothed over +-2 points).
void init_from_slope(AllanCurve& c) {
  const std::size_t n = c.points.size();
  for (int a = 0; a < kAxes; ++a) {
    std::vector<NoiseAlpha> al(n, NoiseAlpha::kWhiteFM);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t i0 = i >= 2 ? i - 2 : 0, i1 = std::min(n - 1, i + 2);
      if (i1 == i0 || c.points[i0].avar[a] <= 0 || c.points[i1].avar[a] <= 0) continue;
      const double mu =
          std::log(c.points[i1].avar[a] / c.points[i0].avar[a]) / std::log(c.points[i1].tau / c.points[i0].tau);
      al[i] = alpha_from_avar_slope(mu);
    }
    set_noise_types(c, a, al);
  }
}

}  // namespace

void set_noise_types(AllanCurve& curve, int axis, const std::vector<NoiseAlpha>& alpha) {
  for (std::size_t i = 0; i < curve.points.size() && i < alpha.size(); ++i)
    update_point(curve.points[i], axis, alpha[i], curve.confidence);
}

AllanCurve make_curve(const AllanSums& sums, double dt, double max_tau_fraction, double confidence) {
  AllanCurve c;
  c.dt = dt;
  c.samples = sums.samples;
  c.confidence = confidence;
  const double m_max = max_tau_fraction * static_cast<double>(sums.samples);
  for (const TauSums& t : sums.taus) {
    if (t.terms == 0 || static_cast<double>(t.m) > m_max) continue;
    AllanPoint p;
    p.m = t.m;
    p.tau = static_cast<double>(t.m) * dt;
    p.clusters = t.terms;
    p.level = t.level;
    p.m_level = t.m_level;
    p.n_phase = (sums.samples >> t.level) + 1;
    const double md = static_cast<double>(t.m);
    for (int a = 0; a < kAxes; ++a) p.avar[a] = t.sum[a] / (2.0 * md * md * static_cast<double>(t.terms));
    c.points.push_back(p);
  }
  init_from_slope(c);
  return c;
}

AllanCurve exact_curve(const std::vector<AxisArray>& y, double dt, const std::vector<std::uint64_t>& ms,
                       double confidence) {
  AllanCurve c;
  c.dt = dt;
  c.samples = y.size();
  c.confidence = confidence;
  const std::size_t n = y.size();
  std::vector<AxisArray> s(n + 1);
  s[0].fill(0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < kAxes; ++a) s[i + 1][a] = s[i][a] + (y[i][a] - y[0][a]);
  for (const std::uint64_t m : ms) {
    if (m == 0 || 2 * m > n) continue;
    AllanPoint p;
    p.m = m;
    p.tau = static_cast<double>(m) * dt;
    p.clusters = n + 1 - 2 * m;
    p.level = 0;
    p.m_level = static_cast<std::uint32_t>(m);
    p.n_phase = n + 1;
    AxisArray acc{};
    for (std::size_t k = 0; k + 2 * m <= n; ++k)
      for (int a = 0; a < kAxes; ++a) {
        const double d = s[k + 2 * m][a] - 2.0 * s[k + m][a] + s[k][a];
        acc[a] += d * d;
      }
    const double md = static_cast<double>(m);
    for (int a = 0; a < kAxes; ++a) p.avar[a] = acc[a] / (2.0 * md * md * static_cast<double>(p.clusters));
    c.points.push_back(p);
  }
  init_from_slope(c);
  return c;
}

}  // namespace imurt::allan
