#include "imurt/methods/static_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace imurt::methods {

Eigen::Vector3d interval_mean(const std::vector<Eigen::Vector3d>& v, const Interval& iv) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  if (iv.size() == 0 || iv.end >= v.size()) return sum;
  for (std::size_t i = iv.start; i <= iv.end; ++i) sum += v[i];
  return sum / static_cast<double>(iv.size());
}

Eigen::Vector3d sample_variance(std::span<const Eigen::Vector3d> samples) {
  // Two passes (mean, then squared deviations): raw counts near 33000 would lose digits in a one-pass sum of squares.
  const std::size_t n = samples.size();
  if (n < 2) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& s : samples) mean += s;
  mean /= static_cast<double>(n);
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (const auto& s : samples) acc += (s - mean).cwiseAbs2();
  return acc / static_cast<double>(n - 1);
}

double window_statistic(std::span<const Eigen::Vector3d> window) {
  return sample_variance(window).norm();
}

Eigen::Vector3d interval_variance(const std::vector<Eigen::Vector3d>& v, const Interval& iv) {
  if (iv.size() < 2 || iv.end >= v.size()) return Eigen::Vector3d::Zero();
  return sample_variance(std::span<const Eigen::Vector3d>(v).subspan(iv.start, iv.size()));
}

std::vector<double> window_variance_norm(const std::vector<Eigen::Vector3d>& v, int window) {
  if (window < 11) window = 11;
  if (window % 2 == 0) ++window;
  const auto w = static_cast<std::size_t>(window);
  const std::size_t h = w / 2;
  if (v.size() <= w) return {};
  std::vector<double> out(v.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = h; i + h < v.size(); ++i)
    out[i] = window_statistic(std::span<const Eigen::Vector3d>(v).subspan(i - h, w));
  return out;
}

std::vector<Interval> detect_static(const std::vector<double>& statistic, double threshold) {
  std::vector<Interval> out;
  bool in_run = false;
  Interval cur;
  for (std::size_t i = 0; i < statistic.size(); ++i) {
    const bool below = statistic[i] < threshold;  // +inf (no full window) is never below
    if (!in_run && below) {
      cur.start = i;
      in_run = true;
    } else if (in_run && !below) {
      cur.end = i - 1;
      out.push_back(cur);
      in_run = false;
    }
  }
  if (in_run) {
    cur.end = statistic.size() - 1;
    out.push_back(cur);
  }
  return out;
}

std::vector<Interval> keep_long(const std::vector<Interval>& intervals, std::size_t min_samples) {
  std::vector<Interval> out;
  for (const auto& iv : intervals)
    if (iv.size() >= min_samples) out.push_back(iv);
  return out;
}

Interval initial_interval(const std::vector<double>& t_s, double duration_s) {
  if (t_s.empty()) return Interval{0, 0};
  std::size_t end = 0;
  while (end < t_s.size() && t_s[end] - t_s[0] < duration_s) ++end;
  // imu_tk builds DataInterval(0, end_idx) with end_idx the first sample past the duration; we keep the samples
  // strictly inside the duration (one sample fewer), which never reaches past a short recording.
  return Interval{0, end == 0 ? 0 : end - 1};
}

double statistic_floor(const std::vector<double>& statistic, double quantile) {
  std::vector<double> finite;
  finite.reserve(statistic.size());
  for (double s : statistic)
    if (std::isfinite(s)) finite.push_back(s);
  if (finite.empty()) return std::numeric_limits<double>::quiet_NaN();
  quantile = std::clamp(quantile, 0.0, 1.0);
  const auto k = static_cast<std::size_t>(quantile * static_cast<double>(finite.size() - 1));
  std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
  return finite[k];
}

}  // namespace imurt::methods
