#include "imurt/sim/faults.hpp"

#include "imurt/core/enum_names.hpp"
#include "imurt/lpbus/lpbus.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace imurt::sim {

const char* fate_name(FrameFate f) noexcept {
  static constexpr EnumNames<FrameFate, 4> kNames{{{FrameFate::kIntact, "intact"},
                                                   {FrameFate::kCorrupted, "corrupted"},
                                                   {FrameFate::kStalled, "stalled"},
                                                   {FrameFate::kUnsent, "unsent"}}};
  return enum_name(f, kNames);
}

FaultInjector::FaultInjector(const FaultConfig& cfg, std::uint64_t seed) : cfg_(cfg), rng_(seed) {
  active_ =
      cfg.bit_error_rate > 0 || cfg.drop_rate > 0 || cfg.drop_xonxoff || cfg.garbage_every_s > 0 || cfg.stall_s > 0;
  to_bit_error_ = next_gap(cfg.bit_error_rate);
  to_drop_ = next_gap(cfg.drop_rate);
  next_garbage_t_ = cfg.garbage_every_s > 0 ? cfg.garbage_every_s : std::numeric_limits<double>::infinity();
}

std::uint64_t FaultInjector::next_gap(double p) noexcept {
  // Geometric number of clean bytes before the next event: O(1) per event instead of one draw per byte.
  if (p <= 0) return std::numeric_limits<std::uint64_t>::max();
  if (p >= 1) return 0;
  const double u = 1.0 - rng_.uniform();  // (0, 1]
  const double g = std::floor(std::log(u) / std::log1p(-p));
  return g > 1e18 ? std::numeric_limits<std::uint64_t>::max() : static_cast<std::uint64_t>(g);
}

bool FaultInjector::in_stall(double t) const noexcept {
  if (cfg_.stall_s <= 0 || cfg_.stall_every_s <= 0 || t < cfg_.stall_every_s) return false;
  // Stalls start at P, 2P, 3P, ... and last S; compared in whole nanoseconds so k / rate lands on the boundary.
  const auto tn = std::llround(t * 1e9), pn = std::llround(cfg_.stall_every_s * 1e9);
  return tn % pn < std::llround(cfg_.stall_s * 1e9);
}

FrameFate FaultInjector::process(std::span<const std::uint8_t> frame, double t, bool is_data,
                                 std::vector<std::uint8_t>& out) {
  const bool faulty = is_data || cfg_.affect_replies;
  if (is_data)
    ++c_.frames_total;
  else
    ++c_.replies_total;
  if (!faulty || !active_) {
    out.insert(out.end(), frame.begin(), frame.end());
    if (is_data) ++c_.frames_intact;
    return FrameFate::kIntact;
  }
  if (in_stall(t)) {
    const auto k = std::llround(t * 1e9) / std::llround(cfg_.stall_every_s * 1e9);
    if (k != last_stall_) {
      last_stall_ = k;
      ++c_.stalls;
    }
    if (is_data) ++c_.frames_stalled;
    return FrameFate::kStalled;
  }
  while (t + 1e-9 >= next_garbage_t_) {
    const auto n = 1 + rng_.below(static_cast<std::uint64_t>(cfg_.garbage_max_bytes));
    for (std::uint64_t i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(rng_.bits() & 0xFF));
    ++c_.garbage_bursts;
    c_.garbage_bytes += n;
    next_garbage_t_ += cfg_.garbage_every_s;
  }
  bool damaged = false;
  last_undetectable_ = false;
  const std::size_t before = out.size();
  for (std::uint8_t b : frame) {
    if (cfg_.drop_xonxoff && (b == 0x11 || b == 0x13)) {
      ++c_.bytes_dropped_xonxoff;
      damaged = true;
      continue;
    }
    if (to_drop_ == 0) {
      to_drop_ = next_gap(cfg_.drop_rate);
      ++c_.bytes_dropped_random;
      damaged = true;
      continue;
    }
    --to_drop_;
    if (to_bit_error_ == 0) {
      to_bit_error_ = next_gap(cfg_.bit_error_rate);
      b = static_cast<std::uint8_t>(b ^ (1u << rng_.below(8)));
      ++c_.bit_errors;
      damaged = true;
    } else {
      --to_bit_error_;
    }
    out.push_back(b);
  }
  const std::size_t written = out.size() - before;
  if (damaged) {
    if (is_data)
      ++c_.frames_corrupted;
    else
      ++c_.replies_corrupted;
    // Does the damaged frame still pass a receiver's checks (start byte, length, checksum, CR LF)?
    const std::span<const std::uint8_t> sent(out.data() + (out.size() - written), written);
    lpbus::Parser check;
    std::size_t valid = 0;
    check.feed(sent, 0, [&](const lpbus::Frame&) { ++valid; });
    last_undetectable_ = valid == 1 && check.stats().bytes_in_frames == sent.size();
    if (last_undetectable_ && is_data) ++c_.frames_undetectable;
    return FrameFate::kCorrupted;
  }
  if (is_data) ++c_.frames_intact;
  return FrameFate::kIntact;
}

void FaultInjector::garble(std::span<std::uint8_t> bytes) noexcept {
  if (!cfg_.baud_mismatch) return;
  for (std::uint8_t& b : bytes) {
    auto g = static_cast<std::uint8_t>(rng_.bits() & 0xFF);
    if (g == lpbus::kStartByte) g = 0xFF;  // a wrong-baud line mostly reads idle-high bits: 0xFF is common
    b = g;
  }
  c_.bytes_garbled += bytes.size();
}

void FaultInjector::mark_unsent(FrameFate was) {
  if (was == FrameFate::kIntact)
    --c_.frames_intact;
  else if (was == FrameFate::kCorrupted)
    --c_.frames_corrupted;
  else
    return;
  ++c_.frames_unsent;
}

std::string fault_log_yaml(const FaultCounters& c, const FaultConfig& f) {
  std::ostringstream o;
  o.precision(17);
  o << "# imurt sim fault log: counts of what was injected (data frames unless noted)\n"
    << "frames_total: " << c.frames_total << "\n"
    << "frames_intact: " << c.frames_intact << "\n"
    << "frames_corrupted: " << c.frames_corrupted << "\n"
    << "frames_undetectable: " << c.frames_undetectable << "\n"
    << "frames_stalled: " << c.frames_stalled << "\n"
    << "frames_unsent: " << c.frames_unsent << "\n"
    << "replies_total: " << c.replies_total << "\n"
    << "replies_corrupted: " << c.replies_corrupted << "\n"
    << "bit_errors: " << c.bit_errors << "\n"
    << "bytes_dropped_random: " << c.bytes_dropped_random << "\n"
    << "bytes_dropped_xonxoff: " << c.bytes_dropped_xonxoff << "\n"
    << "garbage_bursts: " << c.garbage_bursts << "\n"
    << "garbage_bytes: " << c.garbage_bytes << "\n"
    << "stalls: " << c.stalls << "\n"
    << "disconnects: " << c.disconnects << "\n"
    << "reappears: " << c.reappears << "\n"
    << "reappears_foreign: " << c.reappears_foreign << "\n"
    << "reboots: " << c.reboots << "\n"
    << "bytes_garbled: " << c.bytes_garbled << "\n";
  auto times = [&o](const char* key, const std::vector<std::int64_t>& v) {
    o << key << ": [";
    for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
    o << "]\n";
  };
  times("reappear_mono_ns", c.reappear_mono_ns);
  times("reboot_mono_ns", c.reboot_mono_ns);
  o << "config:\n"
    << "  bit_error_rate: " << f.bit_error_rate << "\n"
    << "  drop_rate: " << f.drop_rate << "\n"
    << "  drop_xonxoff: " << (f.drop_xonxoff ? "true" : "false") << "\n"
    << "  garbage_every_s: " << f.garbage_every_s << "\n"
    << "  garbage_max_bytes: " << f.garbage_max_bytes << "\n"
    << "  stall_s: " << f.stall_s << "\n"
    << "  stall_every_s: " << f.stall_every_s << "\n"
    << "  disconnect_after_s: " << f.disconnect_after_s << "\n"
    << "  reappear_after_s: " << f.reappear_after_s << "\n"
    << "  reappear_serial: \"" << f.reappear_serial << "\"\n"
    << "  reboot_every_s: " << f.reboot_every_s << "\n"
    << "  baud_mismatch: " << (f.baud_mismatch ? "true" : "false") << "\n"
    << "  clock_drift_ppm: " << f.clock_drift_ppm << "\n"
    << "  affect_replies: " << (f.affect_replies ? "true" : "false") << "\n";
  return o.str();
}

}  // namespace imurt::sim
