#include "imurt/methods/six_face.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "imurt/text/format.hpp"

namespace imurt::methods {
namespace {

std::string interval_text(const Interval& iv) {
  return "samples " + std::to_string(iv.start) + ".." + std::to_string(iv.end);
}

// Guard for exact (noise-free) data, whose window statistic is 0 in every still window: a threshold of k * 0 would
// find nothing, so a tiny fraction of the largest statistic is added.
double threshold_for(const std::vector<double>& stat, double floor, int k) {
  double max_finite = 0;
  for (double s : stat)
    if (std::isfinite(s) && s > max_finite) max_finite = s;
  return static_cast<double>(k) * floor + 1e-12 * max_finite;
}

struct Assignment {
  std::vector<KnownSegment> segments;
  std::vector<std::string> notes;
  std::string missing;  // faces not found, empty when complete
};

// Assigns each segment to +-axis (|d| >= 0.5 on one axis, d = position of the mean within the range of all means)
// or to rest (all |d| < 0.5, only when allow_rest).
Assignment assign(const std::vector<Eigen::Vector3d>& raw, const std::vector<Interval>& ivs,
                  const Eigen::Vector3d& magnitude, bool allow_rest) {
  Assignment out;
  if (ivs.empty()) {
    out.missing = "+x -x +y -y +z -z";
    return out;
  }
  std::vector<Eigen::Vector3d> means;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& iv : ivs) {
    means.push_back(interval_mean(raw, iv));
    lo = lo.cwiseMin(means.back());
    hi = hi.cwiseMax(means.back());
  }
  const Eigen::Vector3d c = (lo + hi) / 2, h = (hi - lo) / 2;
  bool seen[3][2] = {{false, false}, {false, false}, {false, false}};
  static const char* kAxis = "xyz";
  for (std::size_t s = 0; s < ivs.size(); ++s) {
    Eigen::Vector3d d;
    for (int j = 0; j < 3; ++j) d(j) = h(j) > 0 ? (means[s](j) - c(j)) / h(j) : 0.0;
    Eigen::Index j = 0;
    const double dmax = d.cwiseAbs().maxCoeff(&j);
    KnownSegment seg;
    seg.interval = ivs[s];
    if (dmax >= 0.5) {
      const int sense = d(j) > 0 ? 1 : 0;
      seg.truth = Eigen::Vector3d::Zero();
      seg.truth(j) = (sense ? 1.0 : -1.0) * magnitude(j);
      seg.label = std::string(sense ? "+" : "-") + kAxis[j];
      seen[j][sense] = true;
    } else if (allow_rest) {
      seg.label = "rest";
    } else {
      out.notes.push_back(interval_text(ivs[s]) + " is not near a face (no axis dominates): skipped");
      continue;
    }
    out.segments.push_back(seg);
  }
  for (int j = 0; j < 3; ++j)
    for (int s = 1; s >= 0; --s)
      if (!seen[j][s]) out.missing += std::string(out.missing.empty() ? "" : " ") + (s ? "+" : "-") + kAxis[j];
  return out;
}

}  // namespace

std::optional<corrector::TriadModel> model_from_m(const Eigen::Matrix3d& M, const Eigen::Vector3d& b) {
  Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
  if (!lu.isInvertible() || !M.allFinite()) return std::nullopt;
  const Eigen::Matrix3d A = lu.inverse();  // = T K
  corrector::TriadModel m;
  for (int j = 0; j < 3; ++j) {
    if (A(j, j) == 0 || !std::isfinite(A(j, j))) return std::nullopt;
    m.K(j) = A(j, j);
  }
  m.T = A * m.K.cwiseInverse().asDiagonal();
  for (int j = 0; j < 3; ++j) m.T(j, j) = 1.0;  // exact by construction; remove rounding
  m.b = b;
  return m;
}

LinearFitResult fit_linear_triad(const std::vector<Eigen::Vector3d>& raw, const std::vector<KnownSegment>& segments) {
  LinearFitResult r;
  r.segments = segments;
  if (segments.empty()) {
    r.status = fail("no segments to fit");
    return r;
  }
  // Sufficient statistics per segment: a is constant within a segment, so the normal equations over every sample
  // reduce to counts and means (exactly the same solution as stacking all samples).
  Eigen::Matrix4d xtx = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> xty = Eigen::Matrix<double, 4, 3>::Zero();
  std::vector<Eigen::Vector3d> means;
  double n_total = 0;
  for (const auto& s : segments) {
    if (s.interval.size() == 0 || s.interval.end >= raw.size()) {
      r.status = fail("segment " + interval_text(s.interval) + " lies outside the recording of " +
                      std::to_string(raw.size()) + " samples");
      return r;
    }
    const auto n = static_cast<double>(s.interval.size());
    Eigen::Vector4d x;
    x << 1.0, s.truth;
    means.push_back(interval_mean(raw, s.interval));
    xtx += n * x * x.transpose();
    xty += n * x * means.back().transpose();
    n_total += n;
  }
  const Eigen::Vector4d d = xtx.diagonal().cwiseSqrt();
  if ((d.array() <= 0).any()) {
    r.status = fail("the true inputs never excite an axis (a column of the design is zero): every axis must be driven");
    return r;
  }
  const Eigen::Matrix4d xtx_s = d.cwiseInverse().asDiagonal() * xtx * d.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(xtx_s);
  const double emin = es.eigenvalues()(0), emax = es.eigenvalues()(3);
  r.condition_number = emin > 0 ? std::sqrt(emax / emin) : std::numeric_limits<double>::infinity();
  if (!(r.condition_number < 1e8)) {
    const Eigen::Vector4d v = es.eigenvectors().col(0);
    r.status = fail(text::format(
        "the segments do not determine bias and all three axes (design condition number %.3g); the unobservable "
        "combination is [offset %.2f, x %.2f, y %.2f, z %.2f]: add orientations/rates along it",
        r.condition_number, v(0), v(1), v(2), v(3)));
    return r;
  }
  const Eigen::Matrix4d xtx_inv = xtx.inverse();
  const Eigen::Matrix<double, 4, 3> beta = xtx_inv * xty;
  r.model.b = beta.row(0).transpose();
  r.M = beta.block<3, 3>(1, 0).transpose();

  // Residual sums per output row: within-segment scatter plus the misfit of each segment mean.
  Eigen::Vector3d rss = Eigen::Vector3d::Zero();
  r.residuals.unit = "raw";
  r.residuals.count = static_cast<std::uint64_t>(n_total) * 3;
  double max_abs = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const Eigen::Vector3d pred = r.model.b + r.M * segments[s].truth;
    double seg_ss = 0;
    for (std::size_t i = segments[s].interval.start; i <= segments[s].interval.end; ++i) {
      const Eigen::Vector3d e = raw[i] - pred;
      rss += e.cwiseAbs2();
      seg_ss += e.squaredNorm();
      max_abs = std::max(max_abs, e.cwiseAbs().maxCoeff());
    }
    r.residuals.per_pose_rms.push_back(std::sqrt(seg_ss / (3.0 * static_cast<double>(segments[s].interval.size()))));
  }
  r.residuals.rms = std::sqrt(rss.sum() / (3.0 * n_total));
  r.residuals.max_abs = max_abs;
  r.residuals.final_cost = 0.5 * rss.sum();

  auto model = model_from_m(r.M, r.model.b);
  if (!model) {
    r.status =
        fail("the fitted M is singular or has a zero diagonal in its inverse: check the recording's units and faces");
    return r;
  }
  r.model = *model;

  // Covariance: each output row r is an independent linear fit with sigma_r^2 = RSS_r / (N - 4).
  const double dof = n_total - 4.0;
  Eigen::Vector3d sigma2 = dof > 0 ? Eigen::Vector3d(rss / dof) : Eigen::Vector3d::Zero();
  if (dof <= 0) r.warnings.emplace_back("no degrees of freedom left: standard deviations are not available");
  for (int row = 0; row < 3; ++row) {
    r.std.b(row) = std::sqrt(sigma2(row) * xtx_inv(0, 0));
    for (int c = 0; c < 3; ++c) r.M_std(row, c) = std::sqrt(sigma2(row) * xtx_inv(1 + c, 1 + c));
  }
  // Propagate cov(M) to T and K of A = M^-1 = T K: dA = -A dM A, K_j = A_jj, T_ij = A_ij / K_j.
  const Eigen::Matrix3d A = r.model.T * r.model.K.asDiagonal();
  Eigen::Matrix<double, 12, 9> J = Eigen::Matrix<double, 12, 9>::Zero();  // rows: T(9), K(3); cols: M(r,c)
  for (int mr = 0; mr < 3; ++mr)
    for (int mc = 0; mc < 3; ++mc) {
      const Eigen::Matrix3d dA = -A.col(mr) * A.row(mc);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double Kj = r.model.K(j);
          const double dK = dA(j, j);
          J(3 * i + j, 3 * mr + mc) = dA(i, j) / Kj - A(i, j) * dK / (Kj * Kj);
        }
      for (int j = 0; j < 3; ++j) J(9 + j, 3 * mr + mc) = dA(j, j);
    }
  Eigen::Matrix<double, 9, 9> covM = Eigen::Matrix<double, 9, 9>::Zero();
  for (int row = 0; row < 3; ++row)
    for (int c1 = 0; c1 < 3; ++c1)
      for (int c2 = 0; c2 < 3; ++c2) covM(3 * row + c1, 3 * row + c2) = sigma2(row) * xtx_inv(1 + c1, 1 + c2);
  const Eigen::Matrix<double, 12, 12> covTK = J * covM * J.transpose();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.std.T(i, j) = i == j ? 0.0 : std::sqrt(std::max(0.0, covTK(3 * i + j, 3 * i + j)));
  for (int j = 0; j < 3; ++j) r.std.K(j) = std::sqrt(std::max(0.0, covTK(9 + j, 9 + j)));
  if (r.condition_number > 1e4)
    r.warnings.push_back(
        text::format("poorly conditioned design (condition number %.3g): add orientations", r.condition_number));
  return r;
}

namespace {

LinearFitResult fit_from_recording(const std::vector<Eigen::Vector3d>& raw, int window, std::size_t min_samples,
                                   int k_min, int k_max, const Eigen::Vector3d& magnitude, bool allow_rest,
                                   const char* what) {
  LinearFitResult r;
  const std::vector<double> stat = window_variance_norm(raw, window);
  if (stat.empty()) {
    r.status = fail("the recording has " + std::to_string(raw.size()) + " samples, fewer than the detector window of " +
                    std::to_string(window));
    return r;
  }
  const double floor = statistic_floor(stat);
  std::string tried;
  for (int k = k_min; k <= k_max; ++k) {
    const double thr = threshold_for(stat, floor, k);
    const auto ivs = keep_long(detect_static(stat, thr), min_samples);
    Assignment a = assign(raw, ivs, magnitude, allow_rest);
    if (a.missing.empty()) {
      r = fit_linear_triad(raw, a.segments);
      if (r.status) {
        // A face must be a face: the calibrated segment mean within 10 degrees of its assumed axis. Tilted holds
        // (a multi-pose recording fed to six-face) would otherwise give a confident-looking but wrong fit.
        for (const auto& seg : r.segments) {
          if (seg.truth.norm() == 0) continue;
          const Eigen::Vector3d cal = r.model.apply(interval_mean(raw, seg.interval));
          const double c = cal.normalized().dot(seg.truth.normalized());
          const double deg = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
          if (deg > 10.0) {
            r.status = fail(interval_text(seg.interval) + " (taken as face " + seg.label + ") is " +
                            text::format("%.1f", deg) +
                            " degrees from that axis after calibration: the holds are not the six faces (for arbitrary "
                            "attitudes use multi-pose)");
            return r;
          }
        }
      }
      for (auto& n : a.notes) r.warnings.push_back(n);
      r.warnings.push_back(text::format("static threshold %g x noise floor %.4g", static_cast<double>(k), floor) +
                           " found " + std::to_string(ivs.size()) + " segments");
      return r;
    }
    tried += "\n  k=" + std::to_string(k) + ": " + std::to_string(ivs.size()) + " " + what +
             " segments of >= " + std::to_string(min_samples) + " samples, missing " + a.missing;
  }
  r.status = fail(std::string("could not find every ") + what + " orientation (each axis in both senses):" + tried +
                  "\n  hold each orientation still for longer, or check the recording");
  return r;
}

}  // namespace

LinearFitResult calibrate_six_face(const std::vector<Eigen::Vector3d>& acc, const SixFaceOptions& opt) {
  if (!(opt.gravity > 0) || !std::isfinite(opt.gravity)) {
    LinearFitResult r;
    r.status = fail("local gravity must be a positive number of m/s^2");
    return r;
  }
  return fit_from_recording(acc, opt.window, opt.min_segment_samples, opt.k_min, opt.k_max,
                            Eigen::Vector3d::Constant(opt.gravity), false, "static");
}

LinearFitResult calibrate_rate_table(const std::vector<Eigen::Vector3d>& gyr, const RateTableOptions& opt) {
  if (!(opt.rates.array() > 0).all() || !opt.rates.allFinite()) {
    LinearFitResult r;
    r.status = fail("table rates must be positive numbers of rad/s");
    return r;
  }
  return fit_from_recording(gyr, opt.window, opt.min_segment_samples, opt.k_min, opt.k_max, opt.rates, opt.use_rest,
                            "constant-rate");
}

}  // namespace imurt::methods
