#include "imurt/allan/accumulator.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <string>

namespace imurt::allan {

namespace {
constexpr int kMinPointsPerDecade = 1, kMaxPointsPerDecade = 1000;
constexpr int kMinM0 = 4, kMaxM0 = 1 << 20;
constexpr int kMinLevels = 1, kMaxLevels = 40;

GridConfig clamped(const GridConfig& cfg) noexcept {
  GridConfig c = cfg;
  c.points_per_decade = std::clamp(c.points_per_decade, kMinPointsPerDecade, kMaxPointsPerDecade);
  c.m0 = std::clamp(c.m0, kMinM0, kMaxM0);
  c.max_levels = std::clamp(c.max_levels, kMinLevels, kMaxLevels);
  return c;
}
}  // namespace

Status check_grid(const GridConfig& cfg) {
  if (cfg.points_per_decade < kMinPointsPerDecade || cfg.points_per_decade > kMaxPointsPerDecade)
    return fail("allan: points_per_decade " + std::to_string(cfg.points_per_decade) +
                " out of range, expected 1..1000");
  if (cfg.m0 < kMinM0 || cfg.m0 > kMaxM0)
    return fail("allan: m0 " + std::to_string(cfg.m0) + " out of range, expected 4..2^20");
  if (cfg.max_levels < kMinLevels || cfg.max_levels > kMaxLevels)
    return fail("allan: max_levels " + std::to_string(cfg.max_levels) + " out of range, expected 1..40");
  return {};
}

AllanAccumulator::AllanAccumulator(const GridConfig& requested) : cfg_(clamped(requested)) {
  assert(check_grid(requested) && "AllanAccumulator: the grid must pass check_grid()");
  const GridConfig& cfg = cfg_;
  const auto m0 = static_cast<std::uint64_t>(cfg.m0);
  const std::uint64_t m_limit = m0 << (cfg.max_levels - 1);
  // Grid in samples, then each M mapped to its level and rounded to a multiple of 2^L (deduplicated).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> grid;  // (level, m_level)
  for (int k = 0;; ++k) {
    const double mf = std::round(std::pow(10.0, static_cast<double>(k) / cfg.points_per_decade));
    if (mf > static_cast<double>(m_limit)) break;
    const auto m = static_cast<std::uint64_t>(mf);
    std::uint32_t level = 0;
    while ((m >> level) > m0) ++level;  // smallest L with M / 2^L <= m0
    auto ml =
        static_cast<std::uint32_t>(std::llround(static_cast<double>(m) / std::ldexp(1.0, static_cast<int>(level))));
    if (level > 0 && ml <= m0 / 2) ml = static_cast<std::uint32_t>(m0 / 2 + 1);
    ml = std::max<std::uint32_t>(ml, 1);
    if (ml > m0) ml = static_cast<std::uint32_t>(m0);
    const std::pair<std::uint32_t, std::uint32_t> e{level, ml};
    if (grid.empty() || grid.back() != e) grid.push_back(e);
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  for (const auto& [level, ml] : grid) {
    if (levels_.empty() || levels_.back().shift != level) {
      Level lv;
      lv.shift = level;
      lv.first = taus_.size();
      levels_.push_back(std::move(lv));
    }
    taus_.push_back(Slot{ml, 0, {}});
    m_of_.push_back(static_cast<std::uint64_t>(ml) << level);
    level_of_.push_back(level);
    levels_.back().last = taus_.size();
  }
  for (Level& lv : levels_) {
    std::uint32_t mmax = 0;
    for (std::size_t i = lv.first; i < lv.last; ++i) mmax = std::max(mmax, taus_[i].m_level);
    const std::uint32_t len = std::bit_ceil(2 * mmax + 1);
    lv.mask = len - 1;
    lv.ring.assign(len, AxisArray{});
  }
  reset();
}

void AllanAccumulator::reset() noexcept {
  n_ = 0;
  s_.fill(0.0);
  y0_.fill(0.0);
  for (Slot& t : taus_) {
    t.terms = 0;
    t.sum.fill(0.0);
  }
  for (Level& lv : levels_) {
    lv.count = 0;
    push(lv);  // S[0] = 0 is every level's first phase point
  }
}

void AllanAccumulator::push(Level& lv) noexcept {
  const std::uint64_t k = lv.count;  // index of the phase point being written
  lv.ring[k & lv.mask] = s_;
  lv.count = k + 1;
  const AxisArray& x0 = lv.ring[k & lv.mask];
  for (std::size_t i = lv.first; i < lv.last; ++i) {
    Slot& t = taus_[i];
    const std::uint64_t m = t.m_level;
    if (k < 2 * m) break;  // slots within a level are in increasing m: the rest are not ready either
    const AxisArray& x1 = lv.ring[(k - m) & lv.mask];
    const AxisArray& x2 = lv.ring[(k - 2 * m) & lv.mask];
    for (int a = 0; a < kAxes; ++a) {
      const double d = x0[a] - 2.0 * x1[a] + x2[a];
      t.sum[a] += d * d;
    }
    ++t.terms;
  }
}

void AllanAccumulator::add(const AxisArray& y) noexcept {
  if (n_ == 0) y0_ = y;
  for (int a = 0; a < kAxes; ++a) s_[a] += y[a] - y0_[a];
  ++n_;
  const auto tz = static_cast<std::uint32_t>(std::countr_zero(n_));
  for (Level& lv : levels_) {
    if (lv.shift > tz) break;
    push(lv);
  }
}

std::size_t AllanAccumulator::memory_bytes() const noexcept {
  std::size_t b = sizeof(*this) + taus_.capacity() * sizeof(Slot) + m_of_.capacity() * 8 + level_of_.capacity() * 4;
  for (const Level& lv : levels_) b += sizeof(Level) + lv.ring.capacity() * sizeof(AxisArray);
  return b;
}

void AllanAccumulator::reserve(AllanSums& out) const {
  out.taus.reserve(taus_.size());
}

void AllanAccumulator::copy_sums(AllanSums& out) const {
  out.samples = n_;
  out.taus.resize(taus_.size());  // within reserved capacity: no allocation
  for (std::size_t i = 0; i < taus_.size(); ++i) {
    TauSums& o = out.taus[i];
    o.m = m_of_[i];
    o.level = level_of_[i];
    o.m_level = taus_[i].m_level;
    o.terms = taus_[i].terms;
    o.sum = taus_[i].sum;
  }
}

}  // namespace imurt::allan
