// Multi-pose calibration, private: parameter vectors, solver options, TriadFit filling, formatting.
#include "multi_pose_detail.hpp"

#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <cstdio>

namespace imurt::methods::detail {

std::string fmt(const char* f, double a, double b, double c, double d) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string interval_list(const std::vector<std::size_t>& idx) {
  std::string s;
  for (std::size_t i : idx) {
    if (!s.empty()) s += ',';
    s += std::to_string(i);
  }
  return s;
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

namespace {
// The misalignments both triads have (imu_tk's order: yz, zy, zx) at the start of the parameter vector.
calib_file::TriadStd upper_misalignment_std(const Vec9& sd) {
  calib_file::TriadStd s;
  s.T(0, 1) = sd(0);
  s.T(0, 2) = sd(1);
  s.T(1, 2) = sd(2);
  return s;
}
}  // namespace

calib_file::TriadStd acc_std(const Vec9& sd) {
  calib_file::TriadStd s = upper_misalignment_std(sd);
  s.K = sd.segment<3>(3);
  s.b = sd.segment<3>(6);
  return s;
}

calib_file::TriadStd gyr_std(const Vec9& sd) {
  calib_file::TriadStd s = upper_misalignment_std(sd);
  s.T(1, 0) = sd(3);
  s.T(2, 0) = sd(4);
  s.T(2, 1) = sd(5);
  s.K = sd.segment<3>(6);
  return s;
}

namespace {
std::atomic<bool> g_solver_log_verbose{false};

// glog writes WARNING and above to stderr before InitGoogleLogging (which a library must not call): off unless
// asked, from the first use of the solver on.
bool quiet_glog_once() {
  if (!g_solver_log_verbose.load()) FLAGS_minloglevel = google::GLOG_FATAL;
  return true;
}
}  // namespace

ceres::Solver::Options solver_options(int max_iterations) {
  static const bool quiet = quiet_glog_once();
  (void)quiet;
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;  // as imu_tk; 9 unknowns
  o.max_num_iterations = max_iterations;
  o.minimizer_progress_to_stdout = false;
  o.logging_type = g_solver_log_verbose.load() ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  o.num_threads = 1;
  return o;
}

void take_summary(const ceres::Solver::Summary& sum, SolveSummary& s) {
  s.initial_cost = sum.initial_cost;
  s.final_cost = sum.final_cost;
  s.iterations = static_cast<int>(sum.iterations.size()) - 1;
  s.termination = sum.message;
  s.converged = sum.termination_type == ceres::CONVERGENCE;
}

void fill_fit(TriadFit& fit, const corrector::TriadModel& model, const SolveSummary& s,
              const std::vector<std::size_t>& rejected, const Uncertainty& u,
              calib_file::TriadStd (*std_of)(const Vec9&)) {
  fit.solved = true;
  fit.model = model;
  fit.initial_cost = s.initial_cost;
  fit.iterations = s.iterations;
  fit.termination = s.termination;
  fit.converged = s.converged;
  fit.rejected = rejected;
  fit.condition_number = u.condition;
  fit.weakest_direction = u.weakest;
  if (u.ok) fit.std = std_of(u.std);
}

}  // namespace imurt::methods::detail

namespace imurt::methods {

void set_solver_log(bool verbose) {
  detail::g_solver_log_verbose.store(verbose);
  FLAGS_minloglevel = verbose ? google::GLOG_INFO : google::GLOG_FATAL;
  FLAGS_logtostderr = verbose;
  FLAGS_v = verbose ? 1 : 0;  // Ceres' per-iteration lines are VLOG(1)
}

}  // namespace imurt::methods
