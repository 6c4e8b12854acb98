// Sample rate from the mean step over a window; see rate.hpp.
#include "imurt/readers/rate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace imurt::readers {

namespace {
std::string hz(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g Hz", v);
  return b;
}
}  // namespace

bool RateEstimator::add(Nanoseconds t_ns, Nanoseconds host_ns) noexcept {
  if (full_) return false;
  if (samples_ == 0) {
    t_first_ = t_ns;
    host_first_ = host_ns;
  } else {
    steps_[n_++] = t_ns - t_last_;
  }
  t_last_ = t_ns;
  host_last_ = host_ns;
  ++samples_;
  full_ = n_ == steps_.size() || t_ns - t_first_ >= kMaxSpanNs;
  return !full_;
}

Expected<RateEstimate> RateEstimator::estimate() const {
  if (n_ < kMinSteps)
    return fail(std::to_string(samples_) + " samples, too few to tell the sample rate (at least " +
                std::to_string(kMinSteps + 1) + " needed)");
  std::vector<Nanoseconds> sorted(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(n_));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n_ / 2),
                   sorted.begin() + static_cast<std::ptrdiff_t>(n_));
  const Nanoseconds med = sorted[n_ / 2];
  const auto repeats = static_cast<std::size_t>(
      std::count(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(n_), Nanoseconds{0}));
  // Repeated times (1 % of the steps or more) are a clock printed coarser than the period: the steps around them
  // are whole print counts, not periods, so only the mean over the window tells the period (as imu_utils takes it).
  if ((med <= 0 || repeats * 100 >= n_) && resolution_ == 0) {
    // Times printed coarser than the period (a logger's ms at 1 kHz: steps of 0 and 1 ms) repeat: the mean step over
    // the window is still the period (docs/reliability.md, rule 8: non-decreasing times are accepted).
    if (t_last_ <= t_first_) return fail("the sample times do not advance");
    RateEstimate r;
    const double span = static_cast<double>(t_last_ - t_first_);
    r.rate_hz = static_cast<double>(n_) * 1e9 / span;
    r.steps = n_;
    // Each end of the window is known to one print count (the smallest step that advances): a whole number of Hz
    // within that is the rate.
    Nanoseconds q = 0;
    for (std::size_t i = 0; i < n_; ++i)
      if (steps_[i] > 0 && (q == 0 || steps_[i] < q)) q = steps_[i];
    const double whole = std::round(r.rate_hz);
    if (whole >= 1 && std::abs(r.rate_hz - whole) <= r.rate_hz * 2.0 * static_cast<double>(q) / span) {
      r.rate_hz = whole;
      r.whole_hz = static_cast<std::uint32_t>(whole);
    }
    return r;
  }
  // The steps of an even series: within one count of the median (a clock of `resolution_` counts a period that is
  // not a whole number of counts as the two neighbouring counts), or within half the median for times in ns.
  const Nanoseconds lo = resolution_ > 0 ? med - resolution_ : med / 2;
  const Nanoseconds hi = resolution_ > 0 ? med + resolution_ : med + med / 2;
  Nanoseconds sum = 0;
  std::uint64_t used = 0, doubled = 0, other = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    const Nanoseconds d = steps_[i];
    if (d < lo || d > hi) continue;
    sum += d;
    ++used;
    if (d == 2 * med) ++doubled;
    if (d != med && d != 2 * med) ++other;
  }
  if (used < std::max<std::uint64_t>(kMinSteps, n_ / 2))
    return fail("the sample steps are too irregular to tell a rate (" + std::to_string(used) + " of " +
                std::to_string(n_) + " steps near the median step of " + std::to_string(med) + " ns)");
  if (sum <= 0) return fail("the sample times do not advance");
  double period = static_cast<double>(sum) / static_cast<double>(used);
  // One count per sample with a few steps of two: a rate of one count (500 Hz on LPBUS's 2 ms) with single samples
  // missing, not a rate 10 % below it (no IG1 rate lies between 454 and 500 Hz).
  if (resolution_ > 0 && med == resolution_ && other == 0 && doubled * 10 < used) period = static_cast<double>(med);
  RateEstimate r;
  r.steps = used;
  r.gaps = n_ - used;
  double slack_counts = 0;  // how well the window pins the mean down, in counts (sensor clocks only)
  if (resolution_ > 0 && period != static_cast<double>(med)) {
    // Each gap-free run of the window ends within one count at either end; the runs' errors are independent, so
    // their sum grows as the square root of the runs. Where a step of two periods can fall inside the kept band
    // (rates above 250 Hz on 2 ms counts: 400 Hz loses a sample as a step of 2 or 3 counts, and the 2 is kept as one
    // period), the kept share of single losses is estimated from the visible share (the steps of ceil(2 r) counts
    // left out) and each is counted as the two periods it spans: otherwise 1 % of losses at 400 Hz read as 399 Hz.
    const double q = static_cast<double>(resolution_);
    const double g = static_cast<double>(r.gaps);
    double hidden = 0;
    for (int iter = 0; iter < 2; ++iter) {
      const double two = 2.0 * period / q;  // counts spanned by one loss
      const double two_lo = std::floor(two), p_in = 1.0 - (two - two_lo);
      if (two_lo * q > static_cast<double>(hi) || p_in <= 0.0) break;  // no loss is kept as a period
      if (p_in > 0.9) {  // nearly every loss looks like a period: nothing to estimate them from
        hidden = g;
        break;
      }
      std::uint64_t visible = 0;
      for (std::size_t i = 0; i < n_; ++i)
        if (static_cast<double>(steps_[i]) == (two_lo + 1.0) * q) ++visible;
      // Both kinds of loss step go into the mean as the two periods they span: leaving the visible ones out would
      // bias it the other way (they are the longer half).
      hidden = static_cast<double>(visible) * p_in / (1.0 - p_in);
      const double v = static_cast<double>(visible);
      period = (static_cast<double>(sum) + v * (two_lo + 1.0) * q) / (static_cast<double>(used) + hidden + 2.0 * v);
    }
    slack_counts = 2.0 + std::sqrt(g + 1.0) + 2.0 * std::sqrt(hidden);
  }
  r.rate_hz = 1e9 / period;
  const double whole = std::round(r.rate_hz);
  if (resolution_ > 0) {
    // A whole number of Hz is the rate only when the window pins it down to better than half a Hz; otherwise the
    // rate cannot be told.
    const double bound = r.rate_hz * slack_counts * static_cast<double>(resolution_) / static_cast<double>(sum);
    if (bound >= 0.5)
      return fail("the sample times pin the rate down only to " + hz(r.rate_hz) + " +- " + hz(bound) + " (" +
                  std::to_string(r.gaps) + " gaps in the first " + std::to_string(n_) + " steps)");
    if (whole >= 1 && std::abs(r.rate_hz - whole) <= std::max(bound, 1e-6 * r.rate_hz)) {
      r.rate_hz = whole;
      r.whole_hz = static_cast<std::uint32_t>(whole);
    }
  } else if (whole >= 1 && std::abs(r.rate_hz - whole) <= 1e-6 * r.rate_hz) {
    r.rate_hz = whole;
    r.whole_hz = static_cast<std::uint32_t>(whole);
  }
  // Cross-check with the host clock over the same samples (at least 1 s of it): the periods between the first and
  // the last sample (gaps included) against the host time they took.
  const Nanoseconds host_span = host_last_ - host_first_;
  if (host_first_ > 0 && host_last_ > 0 && host_span >= 1'000'000'000) {
    const double periods = static_cast<double>(t_last_ - t_first_) / (1e9 / r.rate_hz);
    const double host_rate = periods * 1e9 / static_cast<double>(host_span);
    if (std::abs(host_rate / r.rate_hz - 1.0) > 0.05)
      return fail("the sample times say " + hz(r.rate_hz) + " but the host receive times say " + hz(host_rate));
  }
  return r;
}

}  // namespace imurt::readers
