// Multi-pose calibration (see the header). The Ceres problems are formulated in scaled parameters
// p = p0 + s .* x, so that the covariance is computed on a well-conditioned Jacobian whatever the raw units.
#include "imurt/methods/multi_pose.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <time.h>

namespace imurt::methods {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
// Not JacobiSVD<MatrixXd> (default preconditioner): Ceres' dense-SVD covariance instantiates that one inside the
// (non-sanitized) system library, where Eigen allocates with plain malloc; under ASan Eigen's own aligned malloc is
// used instead, and one merged (ODR) definition then frees the other's memory once a covariance has > 16 parameters
// (the drifting acc bias). A type Ceres does not instantiate keeps the two apart.
using SvdX = Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::HouseholderQRPreconditioner>;

Eigen::Matrix3d acc_T(double yz, double zy, double zx) {
  Eigen::Matrix3d T;
  T << 1, -yz, zy, 0, 1, -zx, 0, 0, 1;
  return T;
}

Eigen::Matrix3d gyr_T(double yz, double zy, double zx, double xz, double xy, double yx) {
  Eigen::Matrix3d T;
  T << 1, -yz, zy, xz, 1, -zx, -xy, yx, 1;
  return T;
}

namespace {

constexpr const char* kAccNames[9] = {"a_yz", "a_zy", "a_zx", "s_x", "s_y", "s_z", "b_x", "b_y", "b_z"};
constexpr const char* kGyrNames[9] = {"g_yz", "g_zy", "g_zx", "g_xz", "g_xy", "g_yx", "s_x", "s_y", "s_z"};

std::string fmt(const char* f, double a = 0, double b = 0, double c = 0, double d = 0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

Vec9 acc_params(const corrector::TriadModel& m) {
  Vec9 p;
  p << -m.T(0, 1), m.T(0, 2), -m.T(1, 2), m.K, m.b;
  return p;
}
corrector::TriadModel acc_model(const Vec9& p) {
  corrector::TriadModel m;
  m.T = acc_T(p(0), p(1), p(2));
  m.K = p.segment<3>(3);
  m.b = p.segment<3>(6);
  return m;
}
Vec9 gyr_params(const corrector::TriadModel& m) {
  Vec9 p;
  p << -m.T(0, 1), m.T(0, 2), -m.T(1, 2), m.T(1, 0), -m.T(2, 0), m.T(2, 1), m.K;
  return p;
}
corrector::TriadModel gyr_model(const Vec9& p, const Eigen::Vector3d& b) {
  corrector::TriadModel m;
  m.T = gyr_T(p(0), p(1), p(2), p(3), p(4), p(5));
  m.K = p.segment<3>(6);
  m.b = b;
  return m;
}

// ---- templated kernels (double and ceres::Jet) ----

template <typename J>
Eigen::Matrix<J, 3, 1> apply_acc(const J* p, const Eigen::Vector3d& raw) {
  const J x = (J(raw(0)) - p[6]) * p[3], y = (J(raw(1)) - p[7]) * p[4], z = (J(raw(2)) - p[8]) * p[5];
  return {x - p[0] * y + p[1] * z, y - p[2] * z, z};
}

template <typename J>
Eigen::Matrix<J, 3, 1> apply_gyr(const J* p, const Eigen::Matrix<J, 3, 1>& v) {
  const J x = v(0) * p[6], y = v(1) * p[7], z = v(2) * p[8];
  return {x - p[0] * y + p[1] * z, p[3] * x + y - p[2] * z, -p[4] * x + p[5] * y + z};
}

// q = (w, x, y, z); dq/dt = 0.5 q (x) (0, omega), body rates.
template <typename J>
Eigen::Matrix<J, 4, 1> qdot(const Eigen::Matrix<J, 4, 1>& q, const Eigen::Matrix<J, 3, 1>& w) {
  Eigen::Matrix<J, 4, 1> d;
  d(0) = -q(1) * w(0) - q(2) * w(1) - q(3) * w(2);
  d(1) = q(0) * w(0) + q(2) * w(2) - q(3) * w(1);
  d(2) = q(0) * w(1) + q(3) * w(0) - q(1) * w(2);
  d(3) = q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
  return J(0.5) * d;
}

template <typename J>
void rk4_step(Eigen::Matrix<J, 4, 1>& q, const Eigen::Matrix<J, 3, 1>& w0, const Eigen::Matrix<J, 3, 1>& w1, double dt) {
  const Eigen::Matrix<J, 3, 1> wm = J(0.5) * (w0 + w1);
  const J h(dt), h2(0.5 * dt);
  const Eigen::Matrix<J, 4, 1> k1 = qdot<J>(q, w0);
  const Eigen::Matrix<J, 4, 1> k2 = qdot<J>(q + h2 * k1, wm);
  const Eigen::Matrix<J, 4, 1> k3 = qdot<J>(q + h2 * k2, wm);
  const Eigen::Matrix<J, 4, 1> k4 = qdot<J>(q + h * k3, w1);
  q += h * (J(1.0 / 6.0) * k1 + J(1.0 / 3.0) * k2 + J(1.0 / 3.0) * k3 + J(1.0 / 6.0) * k4);
  using std::sqrt;
  q /= sqrt(q.squaredNorm());
}

template <typename J>
Eigen::Matrix<J, 3, 3> quat_to_R(const Eigen::Matrix<J, 4, 1>& q) {
  const J w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix<J, 3, 3> R;
  R << J(1) - J(2) * (y * y + z * z), J(2) * (x * y - w * z), J(2) * (x * z + w * y),  //
      J(2) * (x * y + w * z), J(1) - J(2) * (x * x + z * z), J(2) * (y * z - w * x),   //
      J(2) * (x * z - w * y), J(2) * (y * z + w * x), J(1) - J(2) * (x * x + y * y);
  return R;
}

// ---- cost functors over scaled parameters x: p = p0 + s .* x ----

struct Scaling {
  Vec9 p0 = Vec9::Zero();
  Vec9 s = Vec9::Ones();
  template <typename J>
  void params(const J* x, J* p) const {
    for (int i = 0; i < 9; ++i) p[i] = J(p0(i)) + J(s(i)) * x[i];
  }
};

struct AccResidual {
  Eigen::Vector3d raw;  // one sample (reference) or an interval mean (default)
  double weight = 1;    // sqrt(sample count) for means
  double g = 9.80665;
  const Scaling* sc = nullptr;
  template <typename J>
  bool operator()(const J* const x, J* r) const {
    J p[9];
    sc->params(x, p);
    const Eigen::Matrix<J, 3, 1> a = apply_acc<J>(p, raw);
    using std::sqrt;
    r[0] = J(weight) * (J(g) - sqrt(a.squaredNorm()));
    return true;
  }
};

// Piecewise-linear acc bias offset d(t) relative to the bias in p (p(6..8) = b at the first knot during the fit).
struct Drift {
  std::vector<double> tau;         // knot times; fewer than 2: constant bias
  std::vector<Eigen::Vector3d> d;  // offset at each knot (d[0] = 0 during the fit); empty: zero
  [[nodiscard]] bool on() const { return tau.size() >= 2; }
  // Segment j (knots j, j+1) holding t and the fraction f in [0, 1] along it.
  void locate(double t, std::size_t& j, double& f) const {
    const std::size_t m = tau.size() - 1;
    j = 0;
    while (j + 1 < m && t >= tau[j + 1]) ++j;
    f = std::clamp((t - tau[j]) / (tau[j + 1] - tau[j]), 0.0, 1.0);
  }
  [[nodiscard]] Eigen::Vector3d at(double t) const {
    if (!on() || d.size() != tau.size()) return Eigen::Vector3d::Zero();
    std::size_t j = 0;
    double f = 0;
    locate(t, j, f);
    return (1.0 - f) * d[j] + f * d[j + 1];
  }
};

// One pose mean against |g| with the bias at the pose's time: b = p_b + off + ds .* ((1 - f) d_j + f d_{j+1}), where
// off is a fixed offset (the fitted drift, when linearising around a solution) and d_0 is not a parameter (it is
// the bias in p): the two-block form serves segment 0, the three-block form the others.
struct AccDriftResidual {
  Eigen::Vector3d raw;  // interval mean minus the fixed offset
  double weight = 1;
  double g = 9.80665;
  double f = 0;
  Eigen::Vector3d ds = Eigen::Vector3d::Ones();
  const Scaling* sc = nullptr;
  template <typename J>
  bool eval(const J* x, const J* d0, const J* d1, J* r) const {
    J p[9];
    sc->params(x, p);
    for (int k = 0; k < 3; ++k) {
      const J dk = d0 ? J(1.0 - f) * d0[k] + J(f) * d1[k] : J(f) * d1[k];
      p[6 + k] += J(ds(k)) * dk;
    }
    const Eigen::Matrix<J, 3, 1> a = apply_acc<J>(p, raw);
    using std::sqrt;
    r[0] = J(weight) * (J(g) - sqrt(a.squaredNorm()));
    return true;
  }
  template <typename J>
  bool operator()(const J* const x, const J* const d1, J* r) const {
    return eval<J>(x, nullptr, d1, r);
  }
  template <typename J>
  bool operator()(const J* const x, const J* const d0, const J* const d1, J* r) const {
    return eval<J>(x, d0, d1, r);
  }
};

// Random-walk prior on consecutive knots: r = w .* (d_b - d_a) (d_a absent: the first knot, which is the bias in p).
struct KnotPrior {
  Eigen::Vector3d w =
      Eigen::Vector3d::Zero();  // per axis: sigma_white * scale / (K_rw sqrt(D)), in the residual's unit
  template <typename J>
  bool operator()(const J* const db, J* r) const {
    for (int k = 0; k < 3; ++k) r[k] = J(w(k)) * db[k];
    return true;
  }
  template <typename J>
  bool operator()(const J* const da, const J* const db, J* r) const {
    for (int k = 0; k < 3; ++k) r[k] = J(w(k)) * (db[k] - da[k]);
    return true;
  }
};

// Adds the prior's residual blocks over knots 1..m (d[0] is fixed: the bias in p); d[k] points to knot k's block.
void add_knot_prior(ceres::Problem& problem, const std::vector<double*>& d, const Eigen::Vector3d& w) {
  for (std::size_t k = 1; k < d.size(); ++k) {
    if (k == 1)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnotPrior, 3, 3>(new KnotPrior{w}), nullptr, d[1]);
    else
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnotPrior, 3, 3, 3>(new KnotPrior{w}), nullptr, d[k - 1],
                               d[k]);
  }
}

struct GyroResidual {
  const std::vector<double>* t = nullptr;
  const std::vector<Eigen::Vector3d>* raw = nullptr;
  std::size_t first = 0, last = 0;  // integrate samples [first, last]
  Eigen::Vector3d bias0, bias1;     // bias at t[first] and t[last], linearly interpolated between
  Eigen::Vector3d u0, u1;           // gravity directions of the two poses
  double fixed_dt = 0;
  const Scaling* sc = nullptr;

  Eigen::Vector3d unbiased(std::size_t i) const {
    const double t0 = (*t)[first], t1 = (*t)[last];
    const double f = t1 > t0 ? ((*t)[i] - t0) / (t1 - t0) : 0.0;
    return (*raw)[i] - (bias0 + f * (bias1 - bias0));
  }
  template <typename J>
  bool operator()(const J* const x, J* r) const {
    J p[9];
    sc->params(x, p);
    // M = T K once per evaluation; the bias-free raw rates stay double (Jet x double is cheap).
    Eigen::Matrix<J, 3, 3> M;
    M << p[6], -p[0] * p[7], p[1] * p[8],  //
        p[3] * p[6], p[7], -p[2] * p[8],   //
        -p[4] * p[6], p[5] * p[7], p[8];
    auto rate = [&](std::size_t i) -> Eigen::Matrix<J, 3, 1> {
      const Eigen::Vector3d v = unbiased(i);
      return M.col(0) * v(0) + M.col(1) * v(1) + M.col(2) * v(2);
    };
    Eigen::Matrix<J, 4, 1> q(J(1), J(0), J(0), J(0));
    Eigen::Matrix<J, 3, 1> w0 = rate(first);
    for (std::size_t i = first; i < last; ++i) {
      const Eigen::Matrix<J, 3, 1> w1 = rate(i + 1);
      const double dt = fixed_dt > 0 ? fixed_dt : (*t)[i + 1] - (*t)[i];
      rk4_step<J>(q, w0, w1, dt);
      w0 = w1;
    }
    const Eigen::Matrix<J, 3, 1> d = quat_to_R<J>(q).transpose() * u0.cast<J>() - u1.cast<J>();
    r[0] = d(0);
    r[1] = d(1);
    r[2] = d(2);
    return true;
  }
};

// ---- uncertainty and observability at a solution ----

struct Uncertainty {
  bool ok = false;
  Vec9 std = Vec9::Zero();
  Mat9 cov = Mat9::Zero();  // of p (unscaled)
  Eigen::MatrixXd cov_full;  // drifting acc bias: of (p with b shifting every knot, knots 1..m alone), unscaled
  double condition = std::numeric_limits<double>::infinity();
  std::string weakest;
  std::string why;
};

// Column-normalised SVD of the Jacobian of `problem` (columns: its parameter blocks in the order added) for the
// condition number and the weakest direction; false with u.why when a column is zero or the condition > 1e7.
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
      if (std::abs(v(idx[static_cast<std::size_t>(k)])) < 0.2) break;
      u.weakest += (k ? " " : "") + std::string(v(idx[static_cast<std::size_t>(k)]) > 0 ? "+" : "-") +
                   names[static_cast<std::size_t>(idx[static_cast<std::size_t>(k)])];
    }
  }
  if (u.condition > 1e7) {  // the covariance would be rank deficient: say why instead of asking Ceres
    u.why =
        fmt("the poses leave a parameter combination undetermined (condition number %.3g): ", u.condition) + u.weakest;
    return false;
  }
  return true;
}

// Jacobian of the scaled problem at x = 0 (p = solution): conditioning() for the condition number and the weakest
// direction; ceres::Covariance (dense SVD) for cov(x), mapped back by s and scaled by sigma^2.
Uncertainty uncertainty(ceres::Problem& problem, double* x, const Scaling& sc, double sigma2,
                        const char* const* names) {
  Uncertainty u;
  if (!conditioning(problem, std::vector<std::string>(names, names + 9), u)) return u;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks{{x, x}};
  if (!cov.Compute(blocks, &problem)) {
    u.why = fmt("the covariance is rank deficient (condition number %.3g): ", u.condition) +
            "the poses do not determine " + u.weakest;
    return u;
  }
  Mat9 cx;
  cov.GetCovarianceBlock(x, x, cx.data());  // symmetric: storage order irrelevant
  u.cov = sigma2 * sc.s.asDiagonal() * cx * sc.s.asDiagonal();
  for (int i = 0; i < 9; ++i) u.std(i) = std::sqrt(std::max(0.0, u.cov(i, i)));
  if (!u.std.allFinite()) {
    u.why = "the covariance is not finite";
    return u;
  }
  u.ok = true;
  return u;
}

ceres::Solver::Options solver_options(int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;  // as imu_tk; 9 unknowns
  o.max_num_iterations = max_iterations;
  o.minimizer_progress_to_stdout = false;
  o.logging_type = ceres::SILENT;
  o.num_threads = 1;
  return o;
}

// ---- accelerometer ----

struct AccInput {
  std::vector<Eigen::Vector3d> obs;  // samples or means
  std::vector<double> weight;        // per obs
  std::vector<std::size_t> pose;     // pose index of each obs
  std::vector<double> t;             // default mode: mean time of each obs, s
  std::vector<double> tau;           // bias knots (>= 2: drifting bias fitted; else constant)
  // Random-walk prior on the knots (drifting bias only): weight of a knot difference, raw units -> residual units,
  // per axis (sigma_white K_a / (K_rw sqrt(D))); zero: no prior.
  Eigen::Vector3d prior_w = Eigen::Vector3d::Zero();
  [[nodiscard]] bool prior() const { return tau.size() >= 2 && (prior_w.array() > 0).all(); }
};

struct AccSolve {
  bool ok = false;
  Vec9 p = Vec9::Zero();
  Drift drift;  // b(t) = p_b + drift.at(t) (off unless the input has knots)
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  std::string termination;
};

// Observation i with the fitted drift removed (the bias in p then applies).
Eigen::Vector3d debiased(const AccInput& in, std::size_t i, const Drift& dr) {
  return dr.on() ? Eigen::Vector3d(in.obs[i] - dr.at(in.t[i])) : in.obs[i];
}

// Weights c_k (sum 1) of the knot values in the mean of b(t) over the observations' samples (weight^2 = count).
std::vector<double> knot_mean_weights(const AccInput& in) {
  std::vector<double> c(in.tau.size(), 0.0);
  const Drift knots{in.tau, {}};
  double n = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    knots.locate(in.t[i], j, f);
    const double w = in.weight[i] * in.weight[i];
    c[j] += w * (1.0 - f);
    c[j + 1] += w * f;
    n += w;
  }
  for (double& v : c) v /= n;
  return c;
}

// Moves the bias in p to the mean of b(t) over the observations (drift then relative to that mean).
void to_mean_bias(const AccInput& in, AccSolve& s) {
  if (!s.drift.on()) return;
  const std::vector<double> c = knot_mean_weights(in);
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < c.size(); ++k) m += c[k] * s.drift.d[k];
  s.p.segment<3>(6) += m;
  for (auto& d : s.drift.d) d -= m;
}

AccSolve solve_acc(const AccInput& in, double g, const Vec9& p_init, int max_iter, const Drift* warm = nullptr) {
  Scaling sc;
  sc.p0 = p_init;  // solve in raw parameters (x = p - p0), as imu_tk does: LM iterates are then imu_tk's
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  const bool drift = in.tau.size() >= 2;
  // Drifting bias: p_b is b at the first knot; blocks d_1..d_m are the knot values relative to it.
  std::vector<Eigen::Vector3d> d(drift ? in.tau.size() : 0, Eigen::Vector3d::Zero());
  if (drift && warm && warm->d.size() == d.size()) {
    sc.p0.segment<3>(6) += warm->d[0];
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = warm->d[k] - warm->d[0];
  }
  if (!drift) {
    for (std::size_t i = 0; i < in.obs.size(); ++i) {
      auto* f = new AccResidual{in.obs[i], in.weight[i], g, &sc};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccResidual, 1, 9>(f), nullptr, x.data());
    }
  } else {
    problem.AddParameterBlock(x.data(), 9);
    for (std::size_t k = 1; k < d.size(); ++k) problem.AddParameterBlock(d[k].data(), 3);
    const Drift knots{in.tau, {}};
    for (std::size_t i = 0; i < in.obs.size(); ++i) {
      std::size_t j = 0;
      double f = 0;
      knots.locate(in.t[i], j, f);
      // d_j and d_{j+1} enter as (1 - f) d_j + f d_{j+1} around their start values: fixed part in the observation.
      auto* r = new AccDriftResidual{in.obs[i], in.weight[i], g, f, Eigen::Vector3d::Ones(), &sc};
      if (j == 0)
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3>(r), nullptr, x.data(),
                                 d[1].data());
      else
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3, 3>(r), nullptr, x.data(),
                                 d[j].data(), d[j + 1].data());
    }
    if (in.prior()) {
      std::vector<double*> blocks;
      for (auto& v : d) blocks.push_back(v.data());
      add_knot_prior(problem, blocks, in.prior_w);
    }
  }
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(max_iter), &problem, &sum);
  AccSolve s;
  s.p = sc.p0 + x;
  if (drift) s.drift = Drift{in.tau, d};
  s.initial_cost = sum.initial_cost;
  s.final_cost = sum.final_cost;
  s.iterations = static_cast<int>(sum.iterations.size()) - 1;
  s.termination = sum.message;
  bool finite = true;
  for (const auto& v : d) finite = finite && v.allFinite();
  s.ok = sum.IsSolutionUsable() && s.p.allFinite() && finite && std::isfinite(s.final_cost) &&
         (s.p.segment<3>(3).array() > 0).all();
  if (s.ok) to_mean_bias(in, s);
  return s;
}

// Uncertainty of an acc solution: scaled problem around p (mis: 1, scale: K, bias: g / K).
Uncertainty acc_uncertainty(const AccInput& in, double g, const Vec9& p, double& sigma2_out) {
  Scaling sc;
  sc.p0 = p;
  for (int j = 0; j < 3; ++j) {
    sc.s(j) = 1.0;
    sc.s(3 + j) = std::abs(p(3 + j));
    sc.s(6 + j) = g / std::abs(p(3 + j));
  }
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  double ss = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    AccResidual f{in.obs[i], in.weight[i], g, &sc};
    double r = 0;
    f(x.data(), &r);
    ss += r * r;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccResidual, 1, 9>(new AccResidual(f)), nullptr, x.data());
  }
  const double dof = static_cast<double>(in.obs.size()) - 9.0;
  sigma2_out = dof > 0 ? ss / dof : 0.0;
  return uncertainty(problem, x.data(), sc, sigma2_out, kAccNames);
}

// Same with a drifting bias (p_b = mean bias, dr relative to it): perturbations x of p (x_b moves every knot) and
// delta_k of knots 1..m; the covariance over all of them (Ceres, dense SVD) is mapped to that of p with b the mean,
// b_mean = p_b + s_b (x_b + sum_k c_k delta_k).
Uncertainty acc_uncertainty(const AccInput& in, double g, const Vec9& p, const Drift& dr, double& sigma2_out) {
  if (!dr.on()) return acc_uncertainty(in, g, p, sigma2_out);
  Scaling sc;
  sc.p0 = p;
  for (int j = 0; j < 3; ++j) {
    sc.s(j) = 1.0;
    sc.s(3 + j) = std::abs(p(3 + j));
    sc.s(6 + j) = g / std::abs(p(3 + j));
  }
  const Eigen::Vector3d ds = sc.s.segment<3>(6);
  const std::size_t m = dr.tau.size() - 1;
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  std::vector<Eigen::Vector3d> delta(m + 1, Eigen::Vector3d::Zero());
  problem.AddParameterBlock(x.data(), 9);
  for (std::size_t k = 1; k <= m; ++k) problem.AddParameterBlock(delta[k].data(), 3);
  double ss = 0;
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    dr.locate(in.t[i], j, f);
    AccDriftResidual r{debiased(in, i, dr), in.weight[i], g, f, ds, &sc};
    double ri = 0;
    r.eval<double>(x.data(), j == 0 ? nullptr : delta[j].data(), delta[j + 1].data(), &ri);
    ss += ri * ri;
    if (j == 0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3>(new AccDriftResidual(r)),
                               nullptr, x.data(), delta[1].data());
    else
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccDriftResidual, 1, 9, 3, 3>(new AccDriftResidual(r)),
                               nullptr, x.data(), delta[j].data(), delta[j + 1].data());
  }
  if (in.prior()) {
    // The prior's residuals are pseudo-observations of the knot differences: their cost counts in sigma^2 and they
    // add as many rows as the knots add unknowns (dof = poses - 9).
    std::vector<double*> blocks;
    for (auto& v : delta) blocks.push_back(v.data());
    const Eigen::Vector3d w = in.prior_w.cwiseProduct(ds);
    add_knot_prior(problem, blocks, w);
    for (std::size_t k = 1; k <= m; ++k) {
      const Eigen::Vector3d dd = (dr.d[k] - dr.d[k - 1]).cwiseProduct(in.prior_w);
      ss += dd.squaredNorm();
    }
  }
  const double n_par = in.prior() ? 9.0 : 9.0 + 3.0 * static_cast<double>(m);
  const double dof = static_cast<double>(in.obs.size()) - n_par;
  sigma2_out = dof > 0 ? ss / dof : 0.0;
  std::vector<std::string> names(kAccNames, kAccNames + 9);
  for (std::size_t k = 1; k <= m; ++k)
    for (const char* a : {"b_x", "b_y", "b_z"}) names.push_back(std::string(a) + "@knot" + std::to_string(k));
  Uncertainty u;
  if (!conditioning(problem, names, u)) return u;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<const double*> blocks{x.data()};
  for (std::size_t k = 1; k <= m; ++k) blocks.push_back(delta[k].data());
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t a = 0; a < blocks.size(); ++a)
    for (std::size_t b = a; b < blocks.size(); ++b) pairs.emplace_back(blocks[a], blocks[b]);
  if (!cov.Compute(pairs, &problem)) {
    u.why = fmt("the covariance is rank deficient (condition number %.3g): ", u.condition) +
            "the poses do not determine " + u.weakest;
    return u;
  }
  const auto n = static_cast<Eigen::Index>(names.size());
  Eigen::MatrixXd C(n, n);
  cov.GetCovarianceMatrix(blocks, C.data());  // symmetric: storage order irrelevant
  const std::vector<double> c = knot_mean_weights(in);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(9, n);
  for (int i = 0; i < 9; ++i) L(i, i) = sc.s(i);
  for (std::size_t k = 1; k <= m; ++k)
    for (int a = 0; a < 3; ++a) L(6 + a, 9 + 3 * static_cast<Eigen::Index>(k - 1) + a) = c[k] * ds(a);
  u.cov = sigma2_out * L * C * L.transpose();
  Eigen::VectorXd D(n);
  for (int i = 0; i < 9; ++i) D(i) = sc.s(i);
  for (Eigen::Index i = 9; i < n; ++i) D(i) = ds((i - 9) % 3);
  u.cov_full = sigma2_out * D.asDiagonal() * C * D.asDiagonal();
  for (int i = 0; i < 9; ++i) u.std(i) = std::sqrt(std::max(0.0, u.cov(i, i)));
  if (!u.std.allFinite()) {
    u.why = "the covariance is not finite";
    return u;
  }
  u.ok = true;
  return u;
}

// Knot times for spacing S over [t0, t1]: round(span / S) equal intervals (at least 1).
std::vector<double> knot_times(double t0, double t1, std::size_t intervals) {
  std::vector<double> tau(intervals + 1);
  for (std::size_t k = 0; k <= intervals; ++k)
    tau[k] = t0 + (t1 - t0) * static_cast<double>(k) / static_cast<double>(intervals);
  return tau;
}

// Empty when every knot interval holds >= min_poses poses whose gravity directions u span all three axes (smallest
// eigenvalue of the mean u u^T >= 0.03; 1/3 for attitudes spread evenly), else which interval fails and why.
std::string knot_check(const std::vector<double>& tau, const std::vector<double>& t_pose,
                       const std::vector<Eigen::Vector3d>& u, std::size_t min_poses) {
  const Drift knots{tau, {}};
  const std::size_t m = tau.size() - 1;
  std::vector<std::size_t> n(m, 0);
  std::vector<Eigen::Matrix3d> S(m, Eigen::Matrix3d::Zero());
  for (std::size_t i = 0; i < t_pose.size(); ++i) {
    std::size_t j = 0;
    double f = 0;
    knots.locate(t_pose[i], j, f);
    ++n[j];
    S[j] += u[i] * u[i].transpose();
  }
  for (std::size_t j = 0; j < m; ++j) {
    const double lmin =
        n[j] ? Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S[j] / static_cast<double>(n[j])).eigenvalues()(0) : 0;
    if (n[j] < min_poses || lmin < 0.03)
      return fmt("knot interval %.0f (t = %.1f .. %.1f s) holds ", static_cast<double>(j), tau[j] - tau[0],
                 tau[j + 1] - tau[0]) +
             std::to_string(n[j]) + " poses" +
             (n[j] >= min_poses ? fmt(" in too similar attitudes (%.3g)", lmin) : "") +
             ", needs >= " + std::to_string(min_poses) + " in attitudes with each axis tilted";
  }
  return {};
}

std::vector<double> acc_pose_residuals(const AccInput& in, double g, const Vec9& p, const Drift& dr,
                                       std::size_t n_poses, bool weighted) {
  std::vector<double> ss(n_poses, 0.0), n(n_poses, 0.0);
  for (std::size_t i = 0; i < in.obs.size(); ++i) {
    const double r = g - apply_acc<double>(p.data(), debiased(in, i, dr)).norm();
    ss[in.pose[i]] += (weighted ? in.weight[i] * in.weight[i] : 1.0) * r * r;
    n[in.pose[i]] += 1.0;
  }
  for (std::size_t k = 0; k < n_poses; ++k) ss[k] = n[k] > 0 ? std::sqrt(ss[k] / n[k]) : 0.0;
  return ss;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Indices to reject: |z| > k * robust sigma, largest first, at most max_count.
std::vector<std::size_t> outliers(const std::vector<double>& z_abs, double robust_sigma, double k, std::size_t max_count) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < z_abs.size(); ++i)
    if (z_abs[i] > k * robust_sigma) idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return z_abs[a] > z_abs[b]; });
  if (idx.size() > max_count) idx.resize(max_count);
  std::sort(idx.begin(), idx.end());
  return idx;
}

// Groups of poses within tol_deg of each other (directions u), as text; empty when all distinct.
std::string similar_poses(const std::vector<Eigen::Vector3d>& u, double tol_deg, std::size_t& distinct) {
  const double cos_tol = std::cos(tol_deg * kPi / 180.0);
  std::vector<int> group(u.size(), -1);
  std::string out;
  distinct = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (group[i] >= 0) continue;
    group[i] = static_cast<int>(distinct++);
    std::string members = std::to_string(i);
    int count = 1;
    for (std::size_t j = i + 1; j < u.size(); ++j)
      if (group[j] < 0 && u[i].dot(u[j]) > cos_tol) {
        group[j] = group[i];
        members += ',';
        members += std::to_string(j);
        ++count;
      }
    if (count > 1) {
      if (!out.empty()) out += "; ";
      out += '{';
      out += members;
      out += '}';
    }
  }
  return out;
}

// Relative uncertainty used to choose the threshold in default mode (dimensionless).
double relative_uncertainty(const Vec9& p, const Vec9& sd, double g) {
  double s = 0;
  for (int j = 0; j < 3; ++j) {
    s += sd(j) * sd(j);
    s += std::pow(sd(3 + j) / p(3 + j), 2);
    s += std::pow(sd(6 + j) * p(3 + j) / g, 2);
  }
  return std::sqrt(s);
}

// ---- gyroscope ----

struct GyroPair {
  std::size_t first, last;
  Eigen::Vector3d bias0, bias1, u0, u1;
  std::size_t pose0;
};

Eigen::Matrix3d integrate_scaled(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                                 const GyroPair& pr, const Vec9& p, double fixed_dt) {
  Scaling sc;
  sc.p0 = p;
  GyroResidual f{&t, &raw, pr.first, pr.last, pr.bias0, pr.bias1, pr.u0, pr.u1, fixed_dt, &sc};
  Eigen::Vector4d q(1, 0, 0, 0);
  Eigen::Vector3d w0 = apply_gyr<double>(p.data(), f.unbiased(pr.first));
  for (std::size_t i = pr.first; i < pr.last; ++i) {
    const Eigen::Vector3d w1 = apply_gyr<double>(p.data(), f.unbiased(i + 1));
    rk4_step<double>(q, w0, w1, fixed_dt > 0 ? fixed_dt : t[i + 1] - t[i]);
    w0 = w1;
  }
  return quat_to_R<double>(q);
}

double gyro_cost(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                 const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt) {
  double c = 0;
  for (const auto& pr : pairs) c += (integrate_scaled(t, raw, pr, p, fixed_dt).transpose() * pr.u0 - pr.u1).squaredNorm();
  return 0.5 * c;
}

Eigen::VectorXd gyro_residuals(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                               const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt) {
  Eigen::VectorXd r(3 * static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i)
    r.segment<3>(3 * static_cast<Eigen::Index>(i)) =
        integrate_scaled(t, raw, pairs[i], p, fixed_dt).transpose() * pairs[i].u0 - pairs[i].u1;
  return r;
}

struct GyroSolve {
  bool ok = false;
  Vec9 p = Vec9::Zero();
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  std::string termination;
};

GyroSolve solve_gyro(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                     const std::vector<GyroPair>& pairs, const Vec9& p_init, double fixed_dt, int max_iter) {
  Scaling sc;
  sc.p0 = p_init;
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  for (const auto& pr : pairs) {
    auto* f = new GyroResidual{&t, &raw, pr.first, pr.last, pr.bias0, pr.bias1, pr.u0, pr.u1, fixed_dt, &sc};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GyroResidual, 3, 9>(f), nullptr, x.data());
  }
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(max_iter), &problem, &sum);
  GyroSolve s;
  s.p = p_init + x;
  s.initial_cost = sum.initial_cost;
  s.final_cost = sum.final_cost;
  s.iterations = static_cast<int>(sum.iterations.size()) - 1;
  s.termination = sum.message;
  s.ok = sum.IsSolutionUsable() && s.p.allFinite() && std::isfinite(s.final_cost);
  return s;
}

Uncertainty gyro_uncertainty(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                             const std::vector<GyroPair>& pairs, const Vec9& p, double fixed_dt, double& sigma2_out) {
  Scaling sc;
  sc.p0 = p;
  for (int j = 0; j < 3; ++j) sc.s(6 + j) = std::abs(p(6 + j));
  ceres::Problem problem;
  Vec9 x = Vec9::Zero();
  for (const auto& pr : pairs) {
    auto* f = new GyroResidual{&t, &raw, pr.first, pr.last, pr.bias0, pr.bias1, pr.u0, pr.u1, fixed_dt, &sc};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GyroResidual, 3, 9>(f), nullptr, x.data());
  }
  const double dof = 3.0 * static_cast<double>(pairs.size()) - 9.0;
  sigma2_out = dof > 0 ? 2.0 * gyro_cost(t, raw, pairs, p, fixed_dt) / dof : 0.0;
  return uncertainty(problem, x.data(), sc, sigma2_out, kGyrNames);
}

// Data-derived initial gyro scale: one common scale s (T = I) minimising the gyro cost, searched on a log grid that
// spans 0.02 .. 20 rad of rotation per median integrated raw rate, both signs, then refined by golden section.
double initial_gyro_scale(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& raw,
                          const std::vector<GyroPair>& pairs, double fixed_dt, std::string& note) {
  std::vector<double> a;
  for (const auto& pr : pairs) {
    double s = 0;
    GyroResidual f{&t, &raw, pr.first, pr.last, pr.bias0, pr.bias1, pr.u0, pr.u1, fixed_dt, nullptr};
    for (std::size_t i = pr.first; i < pr.last; ++i)
      s += f.unbiased(i).norm() * (fixed_dt > 0 ? fixed_dt : t[i + 1] - t[i]);
    a.push_back(s);
  }
  const double a_med = median(a);
  if (!(a_med > 0)) return 0;
  auto cost_of = [&](double s) {
    Vec9 p = Vec9::Zero();
    p.segment<3>(6).setConstant(s);
    return gyro_cost(t, raw, pairs, p, fixed_dt);
  };
  const int n = 31;  // ratio 1.26 between grid points over the factor-1000 span
  const double l0 = std::log(0.02 / a_med), l1 = std::log(20.0 / a_med);
  double best = std::numeric_limits<double>::infinity(), best_l = l0;
  int best_sign = 1;
  for (int sign : {1, -1})
    for (int i = 0; i < n; ++i) {
      const double l = l0 + (l1 - l0) * i / (n - 1);
      const double c = cost_of(sign * std::exp(l));
      if (c < best) {
        best = c;
        best_l = l;
        best_sign = sign;
      }
    }
  const double step = (l1 - l0) / (n - 1);
  double lo = best_l - step, hi = best_l + step;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  double c1 = hi - gr * (hi - lo), c2 = lo + gr * (hi - lo);
  double f1 = cost_of(best_sign * std::exp(c1)), f2 = cost_of(best_sign * std::exp(c2));
  for (int it = 0; it < 40; ++it) {
    if (f1 < f2) {
      hi = c2; c2 = c1; f2 = f1; c1 = hi - gr * (hi - lo); f1 = cost_of(best_sign * std::exp(c1));
    } else {
      lo = c1; c1 = c2; f1 = f2; c2 = lo + gr * (hi - lo); f2 = cost_of(best_sign * std::exp(c2));
    }
  }
  const double s = best_sign * std::exp(0.5 * (lo + hi));
  note = fmt("gyro initial scale from the data: %.6g (1/%.6g) per raw unit, common to all axes", s, 1.0 / s);
  return s;
}

std::string interval_list(const std::vector<std::size_t>& idx) {
  std::string s;
  for (std::size_t i : idx) {
    if (!s.empty()) s += ',';
    s += std::to_string(i);
  }
  return s;
}

}  // namespace

Eigen::Vector3d AccBiasDrift::drift_at(double t_s, const Eigen::Vector3d& b) const {
  if (!modelled || knot_t_s.size() < 2 || knot_b.size() != knot_t_s.size()) return Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> d;
  for (const auto& kb : knot_b) d.push_back(kb - b);
  return Drift{knot_t_s, d}.at(t_s);
}

std::optional<corrector::TriadModel> ellipsoid_initial_guess(const std::vector<Eigen::Vector3d>& means, double gravity,
                                                  std::string& why) {
  if (means.size() < 10) {
    why = "the ellipsoid fit needs at least 10 static poses, got " + std::to_string(means.size());
    return std::nullopt;
  }
  // Normalise so that the design is well conditioned whatever the units (counts near 33000 or m/s^2).
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
  for (const auto& m : means) c0 += m;
  c0 /= static_cast<double>(means.size());
  double s0 = 0;
  for (const auto& m : means) s0 += (m - c0).squaredNorm();
  s0 = std::sqrt(s0 / static_cast<double>(means.size()));
  if (!(s0 > 0)) {
    why = "all static poses have the same mean: the sensor was never turned";
    return std::nullopt;
  }
  Eigen::MatrixXd A(static_cast<Eigen::Index>(means.size()), 10);
  for (std::size_t i = 0; i < means.size(); ++i) {
    const Eigen::Vector3d x = (means[i] - c0) / s0;
    A.row(static_cast<Eigen::Index>(i)) << x(0) * x(0), x(1) * x(1), x(2) * x(2), 2 * x(0) * x(1), 2 * x(0) * x(2),
        2 * x(1) * x(2), x(0), x(1), x(2), 1.0;
  }
  // Algebraic fit x^T Q x + v^T x + c = 0 with |theta| = 1: the right singular vector of the smallest singular value.
  SvdX svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(8) > 1e-9 * sv(0))) {
    why = fmt("the static poses do not span an ellipsoid (design condition %.3g): turn the sensor to more varied "
              "attitudes, including each axis up and down", sv(8) > 0 ? sv(0) / sv(8) : INFINITY);
    return std::nullopt;
  }
  const Eigen::VectorXd th = svd.matrixV().col(9);
  Eigen::Matrix3d Q;
  Q << th(0), th(3), th(4), th(3), th(1), th(5), th(4), th(5), th(2);
  const Eigen::Vector3d v = th.segment<3>(6);
  const Eigen::Vector3d xb = -0.5 * Q.fullPivLu().solve(v);
  // (x - xb)^T Q (x - xb) = xb^T Q xb - c = D; the sign of theta is arbitrary, so Q / D is what must be definite.
  const double D = xb.dot(Q * xb) - th(9);
  if (!(std::abs(D) > 0) || !xb.allFinite()) {
    why = "the ellipsoid fit is degenerate (not a closed surface)";
    return std::nullopt;
  }
  const Eigen::Matrix3d Qm = Q * (gravity * gravity / (D * s0 * s0));
  Eigen::LLT<Eigen::Matrix3d> llt(Qm);
  if (llt.info() != Eigen::Success) {
    why = "the ellipsoid fit is not positive definite (poses too few or too clustered)";
    return std::nullopt;
  }
  const Eigen::Matrix3d U = llt.matrixU();  // Qm = U^T U, U upper triangular: U = T K
  corrector::TriadModel m;
  m.K = U.diagonal();
  m.T = U * m.K.cwiseInverse().asDiagonal();
  m.b = c0 + s0 * xb;
  if (!m.T.allFinite() || !m.K.allFinite() || !m.b.allFinite()) {
    why = "the ellipsoid fit produced non-finite values";
    return std::nullopt;
  }
  return m;
}

Eigen::Matrix3d integrate_rotation(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& w,
                                   std::size_t first, std::size_t last, double fixed_dt) {
  Eigen::Vector4d q(1, 0, 0, 0);
  for (std::size_t i = first; i < last && i + 1 < w.size(); ++i)
    rk4_step<double>(q, w[i], w[i + 1], fixed_dt > 0 ? fixed_dt : t_s[i + 1] - t_s[i]);
  return quat_to_R<double>(q);
}

MultiPoseResult calibrate_multi_pose(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& acc,
                                     const std::vector<Eigen::Vector3d>& gyr, const MultiPoseOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  MultiPoseResult res;
  timespec cpu0{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu0);
  auto finish = [&]() -> MultiPoseResult& {
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    timespec cpu1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu1);
    res.cpu_seconds = static_cast<double>(cpu1.tv_sec - cpu0.tv_sec) + 1e-9 * static_cast<double>(cpu1.tv_nsec - cpu0.tv_nsec);
    return res;
  };
  const bool ref = opt.reference_mode;
  // ---- input checks ----
  if (acc.size() != t.size() || gyr.size() != t.size()) {
    res.error = "acc, gyro and time must have the same number of samples (got " + std::to_string(acc.size()) + ", " +
                std::to_string(gyr.size()) + ", " + std::to_string(t.size()) + ")";
    return finish();
  }
  if (!(opt.gravity > 0) || !std::isfinite(opt.gravity)) {
    res.error = "local gravity must be a positive number of m/s^2";
    return finish();
  }
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!acc[i].allFinite() || !gyr[i].allFinite() || !std::isfinite(t[i])) {
      res.error = "sample " + std::to_string(i) + " holds a non-finite value";
      return finish();
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      res.error = fmt("timestamps must increase: sample %.0f at t = %.9g s follows t = %.9g s", static_cast<double>(i),
                      t[i], t[i - 1]);
      return finish();
    }
  }
  const std::vector<double> stat = window_variance_norm(acc, opt.window);
  const auto t_detector = std::chrono::steady_clock::now();
  if (stat.empty()) {
    res.error = "the recording has " + std::to_string(acc.size()) + " samples, fewer than the detector window";
    return finish();
  }
  double max_stat = 0;
  for (double v : stat)
    if (std::isfinite(v)) max_stat = std::max(max_stat, v);

  // ---- initial static interval: the noise level of a still sensor ----
  if (opt.init_static_s || ref) {
    const double dur = opt.init_static_s.value_or(30.0);
    res.init_interval = initial_interval(t, dur);
    if (res.init_interval.size() < 2) {
      res.error = fmt("the initial static interval of %.3g s holds fewer than 2 samples", dur);
      return finish();
    }
    res.notes.push_back(fmt("initial static interval: %.3g s given (samples 0..%.0f)", dur,
                            static_cast<double>(res.init_interval.end)));
  } else {
    // The still start is where the window statistic stays within 3x its low (10 %) quantile, the level of a still
    // sensor in a recording dominated by static poses.
    const double floor = statistic_floor(stat, 0.1);
    const std::size_t h = static_cast<std::size_t>(opt.window / 2);
    std::size_t i = h;
    // max_stat guard: noise-free data has a zero floor.
    while (i < stat.size() && stat[i] < 3.0 * floor + 1e-9 * max_stat) ++i;
    if (i <= h + static_cast<std::size_t>(opt.window)) {
      res.error = fmt("the recording does not start with a static period (the acc variance at t = %.3g s is %.3g x "
                      "the still level): hold the sensor still for 30-50 s first, or give --init-static",
                      t[h] - t[0], floor > 0 ? stat[h] / floor : INFINITY);
      return finish();
    }
    res.init_interval = Interval{0, i - 1};
    res.notes.push_back(fmt("initial static interval detected: %.3g s (samples 0..%.0f)", t[i - 1] - t[0],
                            static_cast<double>(i - 1)));
  }
  const Eigen::Vector3d init_var = interval_variance(acc, res.init_interval);
  res.init_variance_norm = init_var.norm();
  // Noise-free (synthetic) data: a still variance of exactly 0 would make every threshold 0.
  const double noise = res.init_variance_norm > 1e-9 * max_stat ? res.init_variance_norm : 1e-9 * max_stat;

  // ---- accelerometer bias model: constant, or drifting with knots about `knot_req` s apart ----
  const double span = t.back() - t.front();
  double knot_req = 0;
  bool knot_auto = false;
  if (opt.acc_bias_knot_s && !(std::isfinite(*opt.acc_bias_knot_s) && *opt.acc_bias_knot_s >= 0)) {
    res.error = fmt("acc bias knot spacing must be >= 0 s (0: constant bias), got %g", *opt.acc_bias_knot_s);
    return finish();
  }
  if (!(std::isfinite(opt.acc_bias_rw) && opt.acc_bias_rw >= 0)) {
    res.error =
        fmt("acc bias random walk must be >= 0 m/s^2/sqrt(s) (0: no prior on the knots), got %g", opt.acc_bias_rw);
    return finish();
  }
  if (ref && opt.acc_bias_rw > 0) {
    res.error =
        "reference mode reproduces imu_tk, whose accelerometer bias is constant: the bias random-walk prior "
        "(acc bias rw) is for the default mode only";
    return finish();
  }
  const bool rw_prior = !ref && opt.acc_bias_rw > 0;
  if (ref) {
    if (opt.acc_bias_knot_s && *opt.acc_bias_knot_s > 0) {
      res.error =
          "reference mode reproduces imu_tk, whose accelerometer bias is constant: the bias drift model "
          "(acc bias knots) is for the default mode only";
      return finish();
    }
  } else if (opt.acc_bias_knot_s) {
    knot_req = *opt.acc_bias_knot_s;
    res.acc_bias.how = knot_req > 0 ? fmt("drifting bias, knots every %.4g s requested", knot_req)
                                    : std::string("constant bias requested");
  } else {
    knot_auto = true;
    const double auto_knot = rw_prior ? kAutoKnotPriorS : kAutoKnotS;
    knot_req = span >= kAutoDriftMinRecordS ? auto_knot : 0.0;
    res.acc_bias.how = knot_req > 0
                           ? fmt("automatic: record %.0f s >= %.0f s, drifting bias with knots about %.0f s apart",
                                 span, kAutoDriftMinRecordS, auto_knot)
                           : fmt("automatic: record %.0f s < %.0f s, constant bias", span, kAutoDriftMinRecordS);
  }
  const std::size_t knot_intervals_req =
      knot_req > 0 ? std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(span / knot_req))) : 0;

  // ---- accelerometer: every threshold ----
  const std::size_t n_use = opt.min_interval_samples;  // reference: first n samples; both: minimum interval length
  int best_rank = 1;                                   // 0: the requested bias model; 1: a fallback to constant bias
  std::string best_knot_why;
  Vec9 best_p = Vec9::Zero();
  double best_score = std::numeric_limits<double>::infinity();
  Uncertainty best_u;
  AccSolve best_s;
  AccInput best_in;
  std::vector<std::size_t> best_rejected;
  std::vector<Interval> best_ivs;
  std::string fail_detail;
  for (int k = opt.k_min; k <= opt.k_max; ++k) {
    ThresholdTrial tr;
    tr.k = k;
    tr.threshold = k * noise;
    const auto runs = detect_static(stat, tr.threshold);
    const auto ivs = keep_long(runs, n_use);
    tr.runs = runs.size();
    tr.intervals = ivs.size();
    if (ivs.size() < opt.min_intervals) {
      tr.note = "fewer than " + std::to_string(opt.min_intervals) + " intervals of >= " + std::to_string(n_use) +
                " samples: skipped";
      res.trials.push_back(tr);
      continue;
    }
    AccInput in;
    std::vector<Eigen::Vector3d> means;
    for (std::size_t s = 0; s < ivs.size(); ++s) {
      means.push_back(interval_mean(acc, ivs[s]));
      if (ref) {
        for (std::size_t j = ivs[s].start; j < ivs[s].start + n_use; ++j) {
          in.obs.push_back(acc[j]);
          in.weight.push_back(1.0);
          in.pose.push_back(s);
        }
      } else {
        in.obs.push_back(means.back());
        in.weight.push_back(std::sqrt(static_cast<double>(ivs[s].size())));
        in.pose.push_back(s);
        double ts = 0;
        for (std::size_t j = ivs[s].start; j <= ivs[s].end; ++j) ts += t[j];
        in.t.push_back(ts / static_cast<double>(ivs[s].size()));
      }
    }
    std::string knot_why;  // why the requested drift model is not used for this threshold
    Vec9 p0;
    if (ref) {
      p0 = acc_params(opt.acc_guess);
    } else {
      std::string why;
      auto guess = ellipsoid_initial_guess(means, opt.gravity, why);
      if (!guess) {
        tr.note = "no initial guess: " + why;
        fail_detail = why;
        res.trials.push_back(tr);
        continue;
      }
      p0 = acc_params(*guess);
      if (knot_intervals_req > 0 && rw_prior) {
        // The prior ties every knot to its neighbours: no minimum of poses per interval. Its weight: the white
        // noise of one still sample (per-axis variance of the initial interval, in m/s^2 with the guessed scale)
        // against the random walk over one spacing.
        in.tau = knot_times(t.front(), t.back(), knot_intervals_req);
        const double D = in.tau[1] - in.tau[0];
        const Eigen::Vector3d k_guess = p0.segment<3>(3).cwiseAbs();
        // (floored at 1e-6 m/s^2: noise-free synthetic data would leave sparse intervals undetermined)
        const double white = std::max(1e-6, std::sqrt(init_var.cwiseProduct(k_guess.cwiseAbs2()).mean()));
        in.prior_w = (white / (opt.acc_bias_rw * std::sqrt(D))) * k_guess;
      } else if (knot_intervals_req > 0) {
        // Each knot interval needs poses in varied attitudes (directions from the ellipsoid guess); automatic:
        // widen the spacing until it does; given: keep it or fall back to a constant bias.
        std::vector<Eigen::Vector3d> dirs;
        for (const auto& mn : means) dirs.push_back(guess->apply(mn).normalized());
        for (std::size_t m = knot_intervals_req; m >= 1; --m) {
          const auto tau = knot_times(t.front(), t.back(), m);
          knot_why = knot_check(tau, in.t, dirs, opt.min_poses_per_knot_interval);
          if (knot_why.empty()) {
            in.tau = tau;
            break;
          }
          if (!knot_auto) break;
        }
      }
    }
    AccSolve s = solve_acc(in, opt.gravity, p0, opt.max_iterations);
    std::vector<std::size_t> rejected;
    if (s.ok && !ref) {
      // Outlier rejection: poses whose weighted residual exceeds outlier_sigma robust sigmas; re-solve without them.
      for (int round = 0; round < 3; ++round) {
        std::vector<double> z;
        for (std::size_t i = 0; i < in.obs.size(); ++i)
          z.push_back(
              std::abs(in.weight[i] * (opt.gravity - apply_acc<double>(s.p.data(), debiased(in, i, s.drift)).norm())));
        const double rs = 1.4826 * median(z);
        if (!(rs > 1e-12 * opt.gravity * in.weight[0])) break;  // exact data: nothing to reject
        const auto cap = static_cast<std::size_t>(opt.max_outlier_fraction * static_cast<double>(ivs.size()));
        const std::size_t max_rej = cap > rejected.size() ? cap - rejected.size() : 0;
        auto out = outliers(z, rs, opt.outlier_sigma, max_rej);
        if (out.empty() || in.obs.size() - out.size() < opt.min_intervals) break;
        AccInput kept;
        for (std::size_t i = 0, o = 0; i < in.obs.size(); ++i) {
          if (o < out.size() && out[o] == i) {
            rejected.push_back(in.pose[i]);
            ++o;
            continue;
          }
          kept.obs.push_back(in.obs[i]);
          kept.weight.push_back(in.weight[i]);
          kept.pose.push_back(in.pose[i]);
          if (!in.t.empty()) kept.t.push_back(in.t[i]);
        }
        kept.tau = in.tau;
        kept.prior_w = in.prior_w;
        in = kept;
        const AccSolve s2 = solve_acc(in, opt.gravity, s.p, opt.max_iterations, &s.drift);
        if (!s2.ok) break;
        s = s2;
      }
      std::sort(rejected.begin(), rejected.end());
    }
    tr.final_cost = s.final_cost;
    if (!s.ok) {
      tr.note = "solver failed: " + s.termination;
      res.trials.push_back(tr);
      continue;
    }
    double sigma2 = 0;
    Uncertainty u = acc_uncertainty(in, opt.gravity, s.p, s.drift, sigma2);
    tr.solved = true;
    if (ref) {
      tr.score = s.final_cost;
    } else if (u.ok) {
      tr.score = relative_uncertainty(s.p, u.std, opt.gravity);
    } else {
      tr.score = std::numeric_limits<double>::infinity();
      tr.note = "solved, but " + u.why;
      fail_detail = u.why;
    }
    if (tr.note.empty())
      tr.note = std::to_string(s.iterations) + " iterations" +
                (rejected.empty() ? "" : ", rejected poses " + interval_list(rejected));
    if (s.drift.on())
      tr.note += ", bias knots every " + fmt("%.0f s", (in.tau[1] - in.tau[0]));
    else if (!knot_why.empty())
      tr.note += ", constant bias (" + knot_why + ")";
    res.trials.push_back(tr);
    const int rank = knot_intervals_req > 0 && !s.drift.on() ? 1 : 0;
    const bool better =
        ref ? tr.score < best_score || best_score == std::numeric_limits<double>::infinity()
            : std::isfinite(tr.score) && (rank < best_rank || (rank == best_rank && tr.score < best_score));
    if (better) {
      best_rank = rank;
      best_knot_why = knot_why;
      best_score = tr.score;
      best_p = s.p;
      best_u = u;
      best_s = s;
      best_in = in;
      best_rejected = rejected;
      best_ivs = ivs;
      res.chosen_k = k;
    }
  }
  if (res.chosen_k == 0 || (!ref && !best_u.ok)) {
    std::string counts;
    for (const auto& tr : res.trials)
      counts += "\n  k=" + std::to_string(tr.k) + " (threshold " + fmt("%.4g", tr.threshold) + "): " +
                std::to_string(tr.runs) + " still runs, " + std::to_string(tr.intervals) + " of >= " +
                std::to_string(n_use) + " samples" + (tr.note.empty() ? "" : ": " + tr.note);
    res.error = "accelerometer calibration not possible with this recording:" + counts +
                (fail_detail.empty() ? "" : "\n  last failure: " + fail_detail) +
                "\n  the protocol needs >= " + std::to_string(opt.min_intervals) + " still attitudes of >= " +
                std::to_string(n_use) + " samples each (e.g. 36-50 poses held 1-4 s)";
    if (res.chosen_k != 0 && !best_u.ok && !best_u.weakest.empty())
      res.error += "; weakest parameter combination: " + best_u.weakest;
    return finish();
  }
  res.intervals = best_ivs;
  const std::size_t n_poses = best_ivs.size();
  const Drift& drift = best_s.drift;  // relative to the mean bias best_p(6..8)
  // Mean time of each pose (the drift is linear within a knot interval: b at that time is the pose's mean bias).
  std::vector<double> t_pose(n_poses, 0.0);
  for (std::size_t s = 0; s < n_poses; ++s) {
    for (std::size_t j = best_ivs[s].start; j <= best_ivs[s].end; ++j) t_pose[s] += t[j];
    t_pose[s] /= static_cast<double>(best_ivs[s].size());
  }
  {
    auto& ab = res.acc_bias;
    ab.modelled = drift.on();
    if (drift.on()) {
      ab.knot_spacing_s = drift.tau[1] - drift.tau[0];
      ab.knot_t_s = drift.tau;
      for (const auto& d : drift.d) {
        ab.knot_b.push_back(best_p.segment<3>(6) + d);
        ab.max_abs_drift = ab.max_abs_drift.cwiseMax(d.cwiseAbs());
      }
      if (knot_auto && drift.tau.size() - 1 < knot_intervals_req)
        ab.how += fmt("; widened to %.0f s so that every knot interval holds enough varied poses", ab.knot_spacing_s);
      if (best_in.prior())
        ab.how += fmt("; random-walk prior on the knots (K %.3g m/s^2/sqrt(s), 1 sigma %.3g m/s^2 per spacing)",
                      opt.acc_bias_rw, opt.acc_bias_rw * std::sqrt(ab.knot_spacing_s));
    } else if (knot_intervals_req > 0) {
      ab.how += "; fell back to a constant bias: " + best_knot_why;
      res.warnings.push_back("accelerometer bias drift not modelled (constant bias fitted): " + best_knot_why +
                             (knot_auto ? "" : "; give a larger --acc-bias-knots spacing or record more poses"));
    }
  }
  res.acc.ok = true;
  res.acc.model = acc_model(best_p);
  res.acc.initial_cost = best_s.initial_cost;
  res.acc.iterations = best_s.iterations;
  res.acc.termination = best_s.termination;
  res.acc.rejected = best_rejected;
  res.acc.condition_number = best_u.condition;
  res.acc.weakest_direction = best_u.weakest;
  if (best_u.ok) {
    res.acc.std.T(0, 1) = best_u.std(0);
    res.acc.std.T(0, 2) = best_u.std(1);
    res.acc.std.T(1, 2) = best_u.std(2);
    res.acc.std.K = best_u.std.segment<3>(3);
    res.acc.std.b = best_u.std.segment<3>(6);
  } else {
    res.warnings.push_back("accelerometer standard deviations unavailable: " + best_u.why);
  }
  {
    auto& rs = res.acc.residuals;
    rs.unit = "m/s^2";
    rs.final_cost = best_s.final_cost;
    rs.count = best_in.obs.size();
    // Per pose: RMS of |g| - |T K (a - b)| over that pose's observations (samples or mean), unweighted, in m/s^2.
    rs.per_pose_rms = acc_pose_residuals(best_in, opt.gravity, best_p, drift, n_poses, false);
    double ss = 0, mx = 0;
    for (std::size_t i = 0; i < best_in.obs.size(); ++i) {
      const double r = opt.gravity - apply_acc<double>(best_p.data(), debiased(best_in, i, drift)).norm();
      ss += r * r;
      mx = std::max(mx, std::abs(r));
    }
    rs.rms = std::sqrt(ss / static_cast<double>(best_in.obs.size()));
    rs.max_abs = mx;
    if (!ref) {
      // Re-fill the rejected poses' residuals (they are not in best_in) so the list covers every pose.
      for (std::size_t k : best_rejected)
        rs.per_pose_rms[k] =
            std::abs(opt.gravity - res.acc.model.apply(interval_mean(acc, best_ivs[k]) - drift.at(t_pose[k])).norm());
    }
  }
  if (!best_rejected.empty())
    res.warnings.push_back("accelerometer: rejected " + std::to_string(best_rejected.size()) +
                           " outlier pose(s) (residual > " + fmt("%.3g", opt.outlier_sigma) +
                           " robust sigma): " + interval_list(best_rejected));
  // Gravity directions (calibrated acc mean over each whole interval, with the bias b(t) of each sample).
  std::vector<Eigen::Vector3d> u(n_poses);
  for (std::size_t s = 0; s < n_poses; ++s) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (std::size_t j = best_ivs[s].start; j <= best_ivs[s].end; ++j)
      m += res.acc.model.apply(drift.on() ? Eigen::Vector3d(acc[j] - drift.at(t[j])) : acc[j]);
    u[s] = m.normalized();
  }
  {
    std::size_t distinct = 0;
    const std::string groups = similar_poses(u, 5.0, distinct);
    if (!groups.empty())
      res.notes.push_back("poses within 5 deg of each other (add little information): " + groups);
    if (best_u.condition > 1e3 || distinct < 9)
      res.warnings.push_back(fmt("accelerometer poses excite the parameters poorly (condition number %.3g, ",
                                 best_u.condition) +
                             std::to_string(distinct) + " distinct attitudes); weakest combination: " +
                             best_u.weakest + ". Add attitudes with each axis up and down and tilted in between");
  }

  // ---- gyroscope ----
  const auto t_acc = std::chrono::steady_clock::now();
  const Eigen::Vector3d gyro_bias = interval_mean(gyr, res.init_interval);
  std::vector<Eigen::Vector3d> pose_gyro_mean(n_poses);
  for (std::size_t s = 0; s < n_poses; ++s) pose_gyro_mean[s] = interval_mean(gyr, best_ivs[s]);
  std::vector<GyroPair> pairs;
  std::vector<std::size_t> small_turns;
  for (std::size_t s = 0; s + 1 < n_poses; ++s) {
    GyroPair pr;
    if (ref) {
      // imu_tk: from the last sample of interval i to the sample before interval i+1 starts.
      pr.first = best_ivs[s].end;
      pr.last = best_ivs[s + 1].start - 1;
    } else {
      // A lenient threshold lets an interval's edge reach into the slow start of a rotation; integrating from half
      // a window inside each still interval (still samples add nothing but noise) keeps every bit of the rotation.
      const std::size_t h = static_cast<std::size_t>(opt.window / 2);
      pr.first = std::max(best_ivs[s].start, best_ivs[s].end > h ? best_ivs[s].end - h : 0);
      pr.last = std::min(best_ivs[s + 1].end, best_ivs[s + 1].start + h);
    }
    pr.u0 = u[s];
    pr.u1 = u[s + 1];
    pr.pose0 = s;
    if (ref) {
      pr.bias0 = pr.bias1 = gyro_bias;
    } else {
      // The bias drifts: take it from the still poses on either side, linearly in time between them.
      pr.bias0 = pose_gyro_mean[s];
      pr.bias1 = pose_gyro_mean[s + 1];
    }
    if (pr.last <= pr.first) continue;
    if (std::acos(std::clamp(u[s].dot(u[s + 1]), -1.0, 1.0)) < 5.0 * kPi / 180.0) small_turns.push_back(s);
    pairs.push_back(pr);
  }
  if (pairs.size() < 4) {
    res.error = "gyroscope calibration needs at least 4 rotations between static poses, got " +
                std::to_string(pairs.size());
    return finish();
  }
  if (small_turns.size() * 4 > pairs.size())
    res.warnings.push_back(std::to_string(small_turns.size()) + " of " + std::to_string(pairs.size()) +
                           " rotations turned gravity by less than 5 deg (mostly about the vertical, which the "
                           "residual cannot see): rotate about horizontal axes too");
  Vec9 gp0;
  if (ref) {
    gp0 = gyr_params(opt.gyr_guess);
  } else {
    std::string note;
    const double s0 = initial_gyro_scale(t, gyr, pairs, opt.gyro_dt, note);
    if (!(s0 != 0) || !std::isfinite(s0)) {
      res.error = "gyroscope: the gyro reads no rotation between the static poses (integrated rate is zero): "
                  "check that the gyro file matches the acc file";
      return finish();
    }
    res.notes.push_back(note);
    gp0 = Vec9::Zero();
    gp0.segment<3>(6).setConstant(s0);
  }
  GyroSolve gs = solve_gyro(t, gyr, pairs, gp0, opt.gyro_dt, opt.max_iterations);
  std::vector<std::size_t> g_rejected;
  if (gs.ok && !ref) {
    for (int round = 0; round < 3; ++round) {
      std::vector<double> z;
      for (const auto& pr : pairs)
        z.push_back((integrate_scaled(t, gyr, pr, gs.p, opt.gyro_dt).transpose() * pr.u0 - pr.u1).norm());
      const double rs = median(z) / 1.538;  // median of a 3-D Gaussian vector's norm = 1.538 sigma
      if (!(rs > 1e-12)) break;              // exact data: nothing to reject
      const auto cap = static_cast<std::size_t>(opt.max_outlier_fraction * static_cast<double>(n_poses - 1));
      const std::size_t max_rej = cap > g_rejected.size() ? cap - g_rejected.size() : 0;
      auto out = outliers(z, rs, opt.outlier_sigma, max_rej);
      if (out.empty() || pairs.size() - out.size() < 4) break;
      std::vector<GyroPair> kept;
      for (std::size_t i = 0, o = 0; i < pairs.size(); ++i) {
        if (o < out.size() && out[o] == i) {
          g_rejected.push_back(pairs[i].pose0);
          ++o;
          continue;
        }
        kept.push_back(pairs[i]);
      }
      pairs = kept;
      const GyroSolve g2 = solve_gyro(t, gyr, pairs, gs.p, opt.gyro_dt, opt.max_iterations);
      if (!g2.ok) break;
      gs = g2;
    }
    std::sort(g_rejected.begin(), g_rejected.end());
  }
  if (!gs.ok) {
    res.error = "gyroscope solver failed (" + gs.termination + ")" +
                (ref ? ": check the initial gyro scale guess, or run without --reference-mode (data-derived start)"
                     : ": too few or too similar rotations between static poses");
    return finish();
  }
  double gsigma2 = 0;
  Uncertainty gu = gyro_uncertainty(t, gyr, pairs, gs.p, opt.gyro_dt, gsigma2);
  if (!gu.ok && !ref) {
    res.error = "gyroscope calibration is not determined by these rotations: " + gu.why +
                ". Rotate about all three axes between poses";
    return finish();
  }
  if (!gu.ok) res.warnings.push_back("gyroscope standard deviations unavailable: " + gu.why);
  if (gu.ok && best_u.ok) {
    // The gravity directions come from the calibrated accelerometer: its uncertainty moves them, and with them the
    // gyro solution. First-order propagation: dp_g = -(J^T J)^-1 J^T (dr/dp_a) dp_a, J = dr/dp_g, by central
    // differences; cov_g += S cov_a S^T.
    const Eigen::Index nr = 3 * static_cast<Eigen::Index>(pairs.size());
    Eigen::MatrixXd Jg(nr, 9), Ja(nr, 9);
    for (int k = 0; k < 9; ++k) {
      const double d = std::max(1e-6 * std::abs(gs.p(k)), 1e-9);
      Vec9 pp = gs.p, pm = gs.p;
      pp(k) += d;
      pm(k) -= d;
      Jg.col(k) = (gyro_residuals(t, gyr, pairs, pp, opt.gyro_dt) - gyro_residuals(t, gyr, pairs, pm, opt.gyro_dt)) / (2 * d);
    }
    // The rotations do not depend on the acc parameters: integrate once (same residuals as gyro_residuals).
    std::vector<Eigen::Matrix3d> Rt;
    for (const auto& q : pairs) Rt.push_back(integrate_scaled(t, gyr, q, gs.p, opt.gyro_dt).transpose());
    std::vector<Eigen::Vector3d> pose_mean(n_poses);
    for (std::size_t s = 0; s < n_poses; ++s) pose_mean[s] = interval_mean(acc, best_ivs[s]);
    auto directions = [&](const Vec9& pa, const Drift& dr) {
      const corrector::TriadModel ma = acc_model(pa);
      std::vector<Eigen::Vector3d> uu(n_poses);
      for (std::size_t s = 0; s < n_poses; ++s) uu[s] = ma.apply(pose_mean[s] - dr.at(t_pose[s])).normalized();
      Eigen::VectorXd r(nr);
      for (std::size_t i = 0; i < pairs.size(); ++i)
        r.segment<3>(3 * static_cast<Eigen::Index>(i)) = Rt[i] * uu[pairs[i].pose0] - uu[pairs[i].pose0 + 1];
      return r;
    };
    for (int k = 0; k < 9; ++k) {
      const double d = std::max(best_u.std(k), 1e-12 * std::max(1.0, std::abs(best_p(k))));
      Vec9 pp = best_p, pm = best_p;
      pp(k) += d;
      pm(k) -= d;
      Ja.col(k) = (directions(pp, drift) - directions(pm, drift)) / (2 * d);
    }
    const Mat9 JtJ = Jg.transpose() * Jg;
    if (drift.on() && best_u.cov_full.rows() > 9) {
      // Drifting acc bias: every knot moves the directions of its poses too; propagate the full acc covariance.
      const Eigen::Index na = best_u.cov_full.rows();
      Eigen::MatrixXd Jk(nr, na);
      Jk.leftCols(9) = Ja;
      for (Eigen::Index c = 9; c < na; ++c) {
        const auto knot = static_cast<std::size_t>(1 + (c - 9) / 3);
        const auto axis = static_cast<Eigen::Index>((c - 9) % 3);
        const double d = std::max(std::sqrt(std::max(0.0, best_u.cov_full(c, c))),
                                  1e-12 * std::max(1.0, std::abs(best_p(6 + axis))));
        Drift dp = drift, dm = drift;
        dp.d[knot](axis) += d;
        dm.d[knot](axis) -= d;
        Jk.col(c) = (directions(best_p, dp) - directions(best_p, dm)) / (2 * d);
      }
      const Eigen::MatrixXd S = -JtJ.ldlt().solve(Jg.transpose() * Jk);
      const Eigen::MatrixXd extra = S * best_u.cov_full * S.transpose();
      if (extra.allFinite())
        for (int i = 0; i < 9; ++i) gu.std(i) = std::sqrt(gu.std(i) * gu.std(i) + std::max(0.0, extra(i, i)));
    } else {
      const Eigen::Matrix<double, 9, 9> S = -JtJ.ldlt().solve(Jg.transpose() * Ja);
      const Mat9 extra = S * best_u.cov * S.transpose();
      if (extra.allFinite())
        for (int i = 0; i < 9; ++i) gu.std(i) = std::sqrt(gu.std(i) * gu.std(i) + std::max(0.0, extra(i, i)));
    }
  }
  if (!(gs.p.segment<3>(6).array().abs() > 0).all()) {
    res.error = "gyroscope scale converged to zero: the rotations do not determine it";
    return finish();
  }
  res.gyr.ok = true;
  res.gyr.model = gyr_model(gs.p, gyro_bias);
  res.gyr.initial_cost = gs.initial_cost;
  res.gyr.iterations = gs.iterations;
  res.gyr.termination = gs.termination;
  res.gyr.rejected = g_rejected;
  res.gyr.condition_number = gu.condition;
  res.gyr.weakest_direction = gu.weakest;
  if (gu.ok) {
    res.gyr.std.T(0, 1) = gu.std(0);
    res.gyr.std.T(0, 2) = gu.std(1);
    res.gyr.std.T(1, 2) = gu.std(2);
    res.gyr.std.T(1, 0) = gu.std(3);
    res.gyr.std.T(2, 0) = gu.std(4);
    res.gyr.std.T(2, 1) = gu.std(5);
    res.gyr.std.K = gu.std.segment<3>(6);
    // Bias std: the mean of a still interval; sample scatter / sqrt(n) (white noise).
    const Eigen::Vector3d var = interval_variance(gyr, res.init_interval);
    res.gyr.std.b = (var / static_cast<double>(res.init_interval.size())).cwiseSqrt();
  }
  {
    auto& rs = res.gyr.residuals;
    rs.unit = "1 (unit gravity vector)";
    rs.final_cost = gs.final_cost;
    rs.count = 3 * pairs.size();
    double ss = 0, mx = 0;
    for (const auto& pr : pairs) {
      const Eigen::Vector3d d = integrate_scaled(t, gyr, pr, gs.p, opt.gyro_dt).transpose() * pr.u0 - pr.u1;
      rs.per_pose_rms.push_back(std::sqrt(d.squaredNorm() / 3.0));
      ss += d.squaredNorm();
      mx = std::max(mx, d.cwiseAbs().maxCoeff());
    }
    rs.rms = std::sqrt(ss / static_cast<double>(rs.count));
    rs.max_abs = mx;
  }
  if (!g_rejected.empty())
    res.warnings.push_back("gyroscope: rejected " + std::to_string(g_rejected.size()) +
                           " outlier rotation(s) (from pose i to i+1, i = " + interval_list(g_rejected) + ")");
  if (gu.condition > 1e3)
    res.warnings.push_back(fmt("gyroscope rotations excite the parameters poorly (condition number %.3g); weakest "
                               "combination: ", gu.condition) + gu.weakest);
  res.ok = true;
  using ms = std::chrono::duration<double, std::milli>;
  res.notes.push_back(fmt("time: detector %.1f ms, accelerometer %.1f ms, gyroscope %.1f ms",
                          ms(t_detector - t_start).count(), ms(t_acc - t_detector).count(),
                          ms(std::chrono::steady_clock::now() - t_acc).count()));
  return finish();
}

}  // namespace imurt::methods
