// The CAN sample source (can_source.hpp).
#include "imurt/can_source/can_source.hpp"

#include <algorithm>
#include <string>

namespace imurt::can_source {

namespace {
const char* mode_name(can::Mode m) noexcept {
  return m == can::Mode::kCanOpen ? "CANopen" : "sequential";
}
}  // namespace

CanSource::CanSource(FrameLink& link, const CanSourceConfig& cfg) : link_(link), cfg_(cfg), decoder_(cfg.can) {
  identity_.model = std::string("IG1-CAN node ") + std::to_string(cfg.can.node_id) + " (" + mode_name(cfg.can.mode) +
                    ", " + (cfg.can.precision == can::Precision::k16 ? "16" : "32") + "-bit)";
}

void CanSource::publish() noexcept {
  local_.decoder = decoder_.counters();
  pub_.publish(local_);
}

Status CanSource::connect() {
  if (Status opened = link_.open(); !opened) {
    ++local_.open_failures;
    publish();
    return opened;
  }
  return {};
}

bool CanSource::reopen(Nanoseconds end_time_ns) {
  const Nanoseconds started = monotonic_now();
  Nanoseconds backoff = cfg_.backoff_initial_ns;
  while (!stop_requested()) {
    if (!wait_unless_stopped(*this, backoff)) break;
    if (end_time_ns > 0 && monotonic_now() >= end_time_ns) break;
    if (link_.open()) {
      ++local_.reconnects;
      publish();
      return true;
    }
    ++local_.open_failures;
    publish();
    if (cfg_.give_up_after_ns > 0 && monotonic_now() - started > cfg_.give_up_after_ns) break;
    backoff = std::min(backoff * 2, cfg_.backoff_max_ns);
  }
  return false;
}

Status CanSource::stream(SampleSink& sink, Nanoseconds end_time_ns) {
  Nanoseconds last_sample = monotonic_now();
  bool in_stall = false;
  ImuSample s;
  for (;;) {
    const Nanoseconds now = monotonic_now();
    if (stop_requested() || (end_time_ns > 0 && now >= end_time_ns)) break;
    Nanoseconds deadline = now + cfg_.poll_interval_ns;
    if (end_time_ns > 0) deadline = std::min(deadline, end_time_ns);
    const LinkResult r = link_.read(batch_, deadline);
    if (r.status == LinkStatus::kOk) {
      ++local_.reads;
      bool any = false;
      for (std::size_t i = 0; i < r.frames; ++i) {
        if (!decoder_.feed(batch_[i], s)) continue;
        any = true;
        if (!sink.on_sample(s)) ++local_.ring_overflows;
      }
      if (any) {
        last_sample = monotonic_now();
        in_stall = false;
      }
      publish();
      continue;
    }
    if (r.status == LinkStatus::kTimeout) {
      if (!in_stall && monotonic_now() - last_sample > cfg_.stall_timeout_ns) {
        in_stall = true;
        ++local_.stalls;
        publish();
      }
      continue;
    }
    // Down (or an error, which is handled the same way: close, reopen).
    if (r.status == LinkStatus::kError) ++local_.io_errors;
    link_.close();
    if (link_.is_replay()) break;  // end of the log
    ++local_.link_downs;
    publish();
    if (!cfg_.reconnect) break;
    if (!reopen(end_time_ns)) {
      if (!stop_requested() && !(end_time_ns > 0 && monotonic_now() >= end_time_ns)) {
        publish();
        return fail("gave up reconnecting to " + std::string(link_.name()));
      }
      break;
    }
    decoder_.restart();
    last_sample = monotonic_now();
  }
  link_.close();
  publish();
  return {};
}

}  // namespace imurt::can_source
