// The simulated IG1-CAN (can_runner.hpp).
#include "imurt/sim/can_runner.hpp"

#include <time.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "imurt/can_source/link.hpp"
#include "imurt/sim/device.hpp"
#include "imurt/sim/faults.hpp"
#include "imurt/sim/generator.hpp"
#include "imurt/sim/random.hpp"
#include "imurt/sim/runner.hpp"

namespace imurt::sim {

double heartbeat_period_s(std::uint32_t code) noexcept {
  switch (code) {
    case 0:
      return 0.5;
    case 1:
      return 1;
    case 2:
      return 2;
    case 5:
      return 5;
    case 10:
      return 10;
    default:
      return 0;
  }
}

namespace {

// The error frames the simulated bus produces, in turn: a bus error, error passive, lost arbitration.
can::Frame error_frame(std::uint64_t k) {
  can::Frame f;
  f.err = true;
  f.len = 8;
  switch (k % 3) {
    case 0:
      f.id = can::kErrProtocol | can::kErrBusError;
      break;
    case 1:
      f.id = can::kErrController;
      f.data[1] = can::kCtrlRxPassive;
      break;
    default:
      f.id = can::kErrLostArbitration;
      break;
  }
  return f;
}

}  // namespace

Expected<CanRunResult> run_can_simulation(const SimConfig& cfg_in, const CanRunOptions& opt) {
  if (Status ok = can::validate(opt.can); !ok) return fail(std::move(ok).error());
  if (opt.candump_path.empty() == opt.iface.empty()) return fail("give exactly one of --candump FILE or --can IFACE");
  const double hb_period = heartbeat_period_s(opt.heartbeat_code);
  if (hb_period <= 0)
    return fail("--can-heartbeat " + std::to_string(opt.heartbeat_code) + ": expected 0, 1, 2, 5 or 10");
  const CanFaults& fc = opt.faults;
  if (!(fc.drop_rate >= 0 && fc.drop_rate <= 1)) return fail("--can-drop-rate: expected a probability 0..1");
  if (!(fc.error_every_s >= 0) || !std::isfinite(fc.error_every_s))
    return fail("--can-error-every: expected seconds >= 0");
  if (fc.foreign_node > 127 || (fc.foreign_node != 0 && fc.foreign_node == opt.can.node_id))
    return fail("--can-foreign-node " + std::to_string(fc.foreign_node) + ": expected 1..127, not the node id " +
                std::to_string(opt.can.node_id));
  if (fc.foreign_node != 0 && opt.can.mode == can::Mode::kSequential &&
      std::abs(static_cast<int>(fc.foreign_node) - static_cast<int>(opt.can.node_id)) < can::kFramesPerCycle)
    return fail("--can-foreign-node " + std::to_string(fc.foreign_node) + ": in sequential mode its ids (start id + " +
                std::to_string(fc.foreign_node) + " .. + 3) overlap those of node " + std::to_string(opt.can.node_id) +
                ": expected a node id at least 4 apart");
  if (!(opt.jitter_s >= 0) || !std::isfinite(opt.jitter_s)) return fail("--can-jitter: expected seconds >= 0");
  if (std::fabs(cfg_in.rate_hz - opt.can.rate_hz) > 1e-9)
    return fail("--rate " + std::to_string(cfg_in.rate_hz) + ": the CAN output needs a whole rate of 1..1000 Hz");

  // The device computes every output in wire units (32-bit floats, the configured angle unit); the CAN encoder
  // takes the mapped channels from there and does its own 16-bit rounding.
  SimConfig cfg = cfg_in;
  cfg.device.transmit_mask = lpbus::kValidMask;
  cfg.device.precision32 = true;
  cfg.device.radians = opt.can.gyro_unit == can::GyroUnit::kRad;
  cfg.device.start_in_command_mode = false;
  Generator gen(cfg, /*with_gyro2=*/true);
  if (gen.total_samples() == 0 && !opt.candump_path.empty())
    return fail("--duration 0 (endless) needs --can IFACE; give a duration for --candump");
  Device dev(cfg);
  Rng rng(derive_seed(cfg.seed, 7));
  can::CanConfig foreign = opt.can;
  foreign.node_id = fc.foreign_node;
  can::Decoder truth_decoder(opt.can);  // decodes every cycle as sent: what the driver must give

  WireTruthWriter truth;
  MotionCsvWriter motion;
  if (!opt.truth_path.empty()) {
    if (Status s = truth.open(opt.truth_path); !s) return fail(std::move(s).error());
  }
  if (!opt.motion_path.empty()) {
    if (Status s = motion.open(opt.motion_path); !s) return fail(std::move(s).error());
  }
  can_source::CandumpWriter log;
  can_source::SocketCanLink link(opt.iface, can_source::SocketCanOptions{{}, false, 0});
  if (!opt.candump_path.empty()) {
    if (Status s = log.open(opt.candump_path, opt.log_iface); !s) return fail(std::move(s).error());
  } else if (Status s = link.open(); !s) {
    return fail(std::move(s).error());
  }
  const bool live = opt.candump_path.empty();

  CanRunResult res;
  const Nanoseconds wall0 = monotonic_now();
  const double drift = 1.0 + cfg.faults.clock_drift_ppm * 1e-6;
  const Nanoseconds period = 1'000'000'000LL / opt.can.rate_hz;
  const Nanoseconds spacing = std::min<Nanoseconds>(250'000, period / 8);  // ~one 8-byte frame at 500 kbit/s
  auto stopped = [&] { return opt.stop != nullptr && opt.stop->load(std::memory_order_relaxed); };
  auto emit = [&](const can::Frame& f, Nanoseconds t_log) {
    if (!live) {
      log.write(f, t_log);
      ++res.frames_sent;
      return true;
    }
    if (link.write(f).status != can_source::LinkStatus::kOk) {
      ++res.frames_unsent;
      return false;
    }
    ++res.frames_sent;
    return true;
  };

  std::array<std::uint8_t, lpbus::kMaxEncodedFrame> scratch{};
  std::array<can::Frame, can::kFramesPerCycle> frames{}, foreign_frames{};
  TrueSample ts;
  RawSample rs;
  double next_heartbeat = 0, next_error = fc.error_every_s > 0 ? fc.error_every_s : -1;
  std::uint64_t errors = 0;
  while (!stopped() && gen.next(ts, rs)) {
    ++res.samples;
    if (!opt.motion_path.empty()) motion.write(ts);
    (void)dev.on_sample(ts, rs, scratch);  // the LPBUS frame is not used; last_data() holds every output
    const can::ChannelValues v = can::channels_from(dev.last_data(), opt.can);
    can::encode_cycle(v, opt.can, frames);
    const double real_t = ts.t / drift;
    if (live) {
      const Nanoseconds due = wall0 + static_cast<Nanoseconds>(std::llround(real_t * 1e9));
      const timespec abs{static_cast<time_t>(due / 1'000'000'000LL), static_cast<long>(due % 1'000'000'000LL)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &abs, nullptr);
      if (stopped()) break;
    }
    const Nanoseconds jitter =
        opt.jitter_s > 0 ? static_cast<Nanoseconds>(std::llround(rng.uniform() * opt.jitter_s * 1e9)) : 0;
    Nanoseconds t = opt.log_start_ns + static_cast<Nanoseconds>(std::llround(real_t * 1e9)) + jitter;
    if (live) t = can_source::realtime_now();
    bool intact = true;
    for (const can::Frame& f : frames) {
      if (fc.drop_rate > 0 && rng.uniform() < fc.drop_rate) {
        ++res.frames_dropped;
        intact = false;
        continue;
      }
      if (!emit(f, t)) intact = false;
      t += spacing;
    }
    if (intact) ++res.cycles_intact;
    if (fc.foreign_node != 0) {
      can::encode_cycle(v, foreign, foreign_frames);
      for (const can::Frame& f : foreign_frames) {
        if (emit(f, t)) ++res.foreign_frames;
        t += spacing / 4;
      }
    }
    if (real_t + 1e-9 >= next_heartbeat) {
      next_heartbeat += hb_period;
      if (emit(can::heartbeat_frame(opt.can), t)) ++res.heartbeats;
      t += spacing / 4;
    }
    if (next_error > 0 && real_t + 1e-9 >= next_error) {
      next_error += fc.error_every_s;
      if (emit(error_frame(errors++), t)) ++res.error_frames;
    }
    if (truth.is_open()) {
      ImuSample s;
      for (can::Frame f : frames) {
        f.rx_time_ns = 0;
        (void)truth_decoder.feed(f, s);
      }
      WireTruth wt;
      wt.frame = res.samples - 1;
      wt.ticks = static_cast<std::uint32_t>(res.samples - 1);
      wt.sample = s;
      truth.write(wt, intact ? FrameFate::kIntact : FrameFate::kUnsent, 0);
    }
  }
  res.elapsed_s = static_cast<double>(monotonic_now() - wall0) * 1e-9;
  link.close();
  Status closed_log = log.close();
  Status closed_truth = truth.close();
  Status closed_motion = motion.close();
  if (!closed_log) return fail(std::move(closed_log).error());
  if (!closed_truth) return fail(std::move(closed_truth).error());
  if (!closed_motion) return fail(std::move(closed_motion).error());
  return res;
}

}  // namespace imurt::sim
