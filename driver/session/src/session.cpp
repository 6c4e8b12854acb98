// Device session: handshake, streaming loop, stalls, reconnects (session.hpp, docs/driver.md).
#include "imurt/session/session.hpp"

#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>

#include "imurt/core/enum_names.hpp"

namespace imurt::session {

const char* to_string(SessionState s) noexcept {
  static constexpr EnumNames<SessionState, 7> kNames{{{SessionState::kIdle, "idle"},
                                                      {SessionState::kConnecting, "connecting"},
                                                      {SessionState::kConfiguring, "configuring"},
                                                      {SessionState::kStreaming, "streaming"},
                                                      {SessionState::kReconnecting, "reconnecting"},
                                                      {SessionState::kStopped, "stopped"},
                                                      {SessionState::kFailed, "failed"}}};
  return enum_name(s, kNames);
}

namespace {

// Absolute CLOCK_MONOTONIC sleep; a signal ends it early (the caller re-checks its stop flag).
void sleep_until(Nanoseconds t) noexcept {
  const timespec ts{static_cast<time_t>(t / 1'000'000'000LL), static_cast<long>(t % 1'000'000'000LL)};
  (void)clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

std::string cmd_name(lpbus::Command c) {
  const char* n = lpbus::command_name(static_cast<std::uint16_t>(c));
  return n ? n : std::to_string(static_cast<unsigned>(c));
}

}  // namespace

namespace {
// Until stream(sink, ...) names the real one: samples are decoded and counted, then dropped.
class DiscardSink final : public SampleSink {
 public:
  bool on_sample(const ImuSample&) noexcept override { return true; }
};
DiscardSink g_discard;
}  // namespace

Session::Session(transport::Transport& transport, const SessionConfig& cfg) : Session(transport, cfg, g_discard) {}

Session::Session(transport::Transport& transport, const SessionConfig& cfg, SampleSink& sink)
    : transport_(transport),
      cfg_(cfg),
      sink_(&sink),
      check_(cfg.stream_rate_hz),
      clock_([&] {
        clock::ClockMapperConfig c = cfg.clock;
        c.stream_rate_hz = cfg.stream_rate_hz;
        return c;
      }()),
      schedule_(std::clamp<Nanoseconds>(cfg.read_period_ns, 1, cfg.poll_interval_ns)) {}

void Session::set_state(SessionState s) noexcept {
  state_.store(static_cast<std::uint8_t>(s), std::memory_order_relaxed);
}

void Session::publish() noexcept {
  local_.parser = parser_.stats();
  pub_.publish(local_);
}

SessionStats Session::stats() const noexcept {
  SessionStats s;
  static_cast<SessionCounters&>(s) = pub_.snapshot();
  s.state = static_cast<SessionState>(state_.load(std::memory_order_relaxed));
  return s;
}

// ---- handshake --------------------------------------------------------------------------------------------------

Session::Reply Session::request(lpbus::Command cmd, const std::uint32_t* value, std::uint8_t* reply,
                                std::size_t& reply_len, const std::array<std::uint32_t, 16>* mapping) {
  std::array<std::uint8_t, lpbus::frame_size(64)> out{};
  const std::size_t n = mapping ? lpbus::encode_command_can_mapping(cfg_.sensor_id, *mapping, out)
                        : value ? lpbus::encode_command_u32(cfg_.sensor_id, cmd, *value, out)
                                : lpbus::encode_command(cfg_.sensor_id, cmd, out);
  const bool is_get =
      !value && !mapping && cmd != lpbus::Command::kGotoCommandMode && cmd != lpbus::Command::kGotoStreamMode;
  for (int attempt = 0; attempt <= cfg_.retries; ++attempt) {
    if (attempt > 0) ++local_.retries;
    const Nanoseconds deadline = monotonic_now() + cfg_.ack_timeout_ns;
    const transport::IoResult w = transport_.write(std::span<const std::uint8_t>(out.data(), n), deadline);
    if (w.status == transport::IoStatus::kEof) return Reply::kHangup;
    if (w.status == transport::IoStatus::kError) {
      ++local_.io_errors;
      return Reply::kIoError;
    }
    Reply got = Reply::kTimeout;
    bool done = false;
    while (!done) {
      const transport::IoResult r = transport_.read(rx_, deadline);
      if (r.status == transport::IoStatus::kTimeout) break;
      if (r.status == transport::IoStatus::kEof) return Reply::kHangup;
      if (r.status == transport::IoStatus::kError) {
        ++local_.io_errors;
        return Reply::kIoError;
      }
      local_.bytes_read += r.bytes;
      parser_.feed(std::span<const std::uint8_t>(rx_.data(), r.bytes), r.host_time_ns, [&](const lpbus::Frame& f) {
        if (done) return;
        if (f.command == static_cast<std::uint16_t>(lpbus::Command::kAck) && !is_get) {
          got = Reply::kAck;
          done = true;
        } else if (f.command == static_cast<std::uint16_t>(lpbus::Command::kNack)) {
          got = Reply::kNack;
          done = true;
        } else if (is_get && f.command == static_cast<std::uint16_t>(cmd)) {
          reply_len = std::min<std::size_t>(f.payload.size(), reply_len);
          std::memcpy(reply, f.payload.data(), reply_len);
          got = Reply::kValue;
          done = true;
        }
        // anything else (data frames still in flight, stale replies) is ignored
      });
    }
    if (done) {
      if (got == Reply::kNack) ++local_.nacks;
      return got;
    }
    ++local_.ack_timeouts;
  }
  return Reply::kTimeout;
}

Status Session::handshake() {
  const std::string where = std::string(transport_.name()) + " at " + std::to_string(cfg_.baud) + " baud";
  std::uint8_t buf[64];
  std::size_t len = 0;
  auto fail_io = [&](Reply r, lpbus::Command c) -> Status {
    return fail(r == Reply::kHangup ? "device on " + std::string(transport_.name()) + " hung up during " + cmd_name(c)
                                    : "I/O error on " + std::string(transport_.name()) + " during " + cmd_name(c));
  };
  set_state(SessionState::kConfiguring);
  const std::uint64_t frames_before = parser_.stats().frames_ok;
  const std::uint64_t bytes_before = local_.bytes_read;
  Reply r = request(lpbus::Command::kGotoCommandMode, nullptr, buf, len);
  if (r == Reply::kTimeout) {
    const std::uint64_t frames = parser_.stats().frames_ok - frames_before;
    const std::uint64_t bytes = local_.bytes_read - bytes_before;
    if (frames == 0) {
      std::string e = "no LPBUS reply on " + where + ": wrong port or baud?";
      if (bytes > 0) e += " (" + std::to_string(bytes) + " bytes received, none formed an LPBUS frame)";
      return fail(std::move(e));
    }
    return fail("the device on " + where + " sends LPBUS frames but did not acknowledge GOTO_COMMAND_MODE (" +
                std::to_string(cfg_.retries + 1) + " tries)");
  }
  if (r == Reply::kNack) return fail("device on " + where + " refused GOTO_COMMAND_MODE (NACK)");
  if (r != Reply::kAck) return fail_io(r, lpbus::Command::kGotoCommandMode);

  struct Get {
    lpbus::Command cmd;
    std::string* out;
  } gets[] = {{lpbus::Command::kGetSensorModel, &device_.model},
              {lpbus::Command::kGetFirmwareInfo, &device_.firmware},
              {lpbus::Command::kGetSerialNumber, &device_.serial},
              {lpbus::Command::kGetFilterVersion, &device_.filter_version}};
  for (auto& g : gets) {
    len = sizeof buf;
    r = request(g.cmd, nullptr, buf, len);
    if (r == Reply::kValue) {
      *g.out = std::string(lpbus::decode_string24(std::span<const std::uint8_t>(buf, len)));
    } else if (r == Reply::kHangup || r == Reply::kIoError) {
      return fail_io(r, g.cmd);
    } else {
      g.out->clear();  // identification is informative only: a device without it can still stream
    }
  }

  const std::uint32_t mask = cfg_.format.mask;
  const std::uint32_t rate = cfg_.stream_rate_hz;
  const std::uint32_t precision = cfg_.format.precision32 ? 1u : 0u;
  const std::uint32_t radians = cfg_.format.radians ? 1u : 0u;
  struct Set {
    lpbus::Command cmd;
    std::uint32_t value;
  } sets[] = {{lpbus::Command::kSetImuTransmitData, mask},
              {lpbus::Command::kSetStreamFreq, rate},
              {lpbus::Command::kSetLpbusDataPrecision, precision},
              {lpbus::Command::kSetDegradOutput, radians}};
  for (auto& s : sets) {
    if (s.cmd == lpbus::Command::kSetStreamFreq) {
      // A device already running at the wanted rate is left alone: the simulator (and some firmware) streams at
      // rates outside the settable set (e.g. 400 Hz), which SET_STREAM_FREQ would refuse.
      len = sizeof buf;
      r = request(lpbus::Command::kGetStreamFreq, nullptr, buf, len);
      if (r == Reply::kHangup || r == Reply::kIoError) return fail_io(r, lpbus::Command::kGetStreamFreq);
      if (r == Reply::kValue) {
        const auto current = lpbus::decode_u32(std::span<const std::uint8_t>(buf, len));
        if (current && *current == s.value) continue;
      }
    }
    len = 0;
    r = request(s.cmd, &s.value, buf, len);
    if (r == Reply::kAck) continue;
    if (r == Reply::kNack) {
      char v[32];
      std::snprintf(v, sizeof v, s.cmd == lpbus::Command::kSetImuTransmitData ? "0x%X" : "%u", s.value);
      return fail("device on " + where + " refused " + cmd_name(s.cmd) + " " + v + " (NACK)");
    }
    if (r == Reply::kTimeout)
      return fail("no ACK for " + cmd_name(s.cmd) + " from " + where + " after " + std::to_string(cfg_.retries + 1) +
                  " tries");
    return fail_io(r, s.cmd);
  }
  if (cfg_.verify_mask) {
    len = sizeof buf;
    r = request(lpbus::Command::kGetImuTransmitData, nullptr, buf, len);
    if (r == Reply::kHangup || r == Reply::kIoError) return fail_io(r, lpbus::Command::kGetImuTransmitData);
    const auto got = r == Reply::kValue ? lpbus::decode_u32(std::span<const std::uint8_t>(buf, len)) : std::nullopt;
    if (!got)
      return fail("device on " + where + " did not report its transmit mask (GET_IMU_TRANSMIT_DATA): cannot tell " +
                  "whether it streams the outputs asked for");
    if (*got != mask) {
      char v[128];
      std::snprintf(v, sizeof v, "transmit mask 0x%X after SET_IMU_TRANSMIT_DATA 0x%X (missing 0x%X, extra 0x%X)", *got,
                    mask, mask & ~*got, *got & ~mask);
      return fail("device on " + where + " streams " + v);
    }
  }
  if (cfg_.can_output) {
    if (Status can = configure_can_output(where); !can) return can;
  }
  len = 0;
  r = request(lpbus::Command::kGotoStreamMode, nullptr, buf, len);
  if (r == Reply::kTimeout || r == Reply::kNack)
    return fail(std::string(r == Reply::kNack ? "device refused" : "no ACK for") + " GOTO_STREAM_MODE on " + where);
  if (r != Reply::kAck) return fail_io(r, lpbus::Command::kGotoStreamMode);
  return {};
}

// The CAN output registers (LPBUS 110-121), in command mode; GET_IMU_ID checks the node id the listener expects.
Status Session::configure_can_output(const std::string& where) {
  const CanOutputSettings& c = *cfg_.can_output;
  std::uint8_t buf[64];
  std::size_t len = sizeof buf;
  Reply r = request(lpbus::Command::kGetImuId, nullptr, buf, len);
  if (r == Reply::kValue) {
    const auto id = lpbus::decode_u32(std::span<const std::uint8_t>(buf, len));
    if (id && *id != c.node_id)
      return fail("device on " + where + " has IMU id " + std::to_string(*id) + " (its CAN node id), not " +
                  std::to_string(c.node_id) + ": give --can-node-id " + std::to_string(*id));
  }
  struct Set {
    lpbus::Command cmd;
    std::uint32_t value;
  } sets[] = {{lpbus::Command::kSetCanMode, c.mode},
              {lpbus::Command::kSetCanStartId, c.start_id},
              {lpbus::Command::kSetCanDataPrecision, c.precision},
              {lpbus::Command::kSetCanBaudrate, c.baud_kbps},
              {lpbus::Command::kSetCanHeartbeat, c.heartbeat},
              {lpbus::Command::kSetCanMapping, 0}};
  auto refused = [&where](Reply why, lpbus::Command cmd, const std::uint32_t* value) -> Status {
    char v[16] = "";
    if (value != nullptr) std::snprintf(v, sizeof v, " %u", *value);
    const std::string what = cmd_name(cmd) + v;
    if (why == Reply::kNack) return fail("device on " + where + " refused " + what + " (NACK)");
    if (why == Reply::kTimeout) return fail("no ACK for " + what + " from " + where);
    return fail((why == Reply::kHangup ? "device hung up during " : "I/O error during ") + what + " on " + where);
  };
  for (auto& s : sets) {
    len = 0;
    const bool is_mapping = s.cmd == lpbus::Command::kSetCanMapping;
    r = request(s.cmd, is_mapping ? nullptr : &s.value, buf, len, is_mapping ? &c.mapping : nullptr);
    if (r == Reply::kAck) continue;
    return refused(r, s.cmd, is_mapping ? nullptr : &s.value);
  }
  return {};
}

Status Session::connect() {
  set_state(SessionState::kConnecting);
  transport_.close();
  Status opened = transport_.open();
  if (!opened) {
    ++local_.open_failures;
    publish();
    set_state(SessionState::kFailed);
    return opened;
  }
  parser_.reset();
  check_.reset();  // a new stream: the first two frames lock it again
  if (cfg_.configure) {
    const DeviceIdentity before = device_;
    Status configured = handshake();
    if (configured && cfg_.require_same_device && have_first_device_) {
      // Another unit on the port (a swapped sensor, a different device answering): not streamed as this one.
      auto differs = [](const std::string& a, const std::string& b) { return !a.empty() && !b.empty() && a != b; };
      if (differs(device_.serial, first_device_.serial) || differs(device_.model, first_device_.model)) {
        ++local_.foreign_devices;
        configured = fail("device on " + std::string(transport_.name()) + " is " + device_.hardware_id() + ", not " +
                          first_device_.hardware_id() + " (the device this session started with): not streaming it");
        device_ = before;
      }
    }
    publish();
    if (!configured) {
      transport_.close();
      set_state(SessionState::kFailed);
      return configured;
    }
    if (!have_first_device_) {
      first_device_ = device_;
      have_first_device_ = true;
    }
  }
  started_streaming();
  return {};
}

void Session::started_streaming() {
  // The device may have restarted while the stream was down: its counter is then behind the last one seen even
  // when it ran for less than the unwrapper's 1 s of "out of order" (a reset, not 0.3 s of frames with one time).
  unwrap_.interrupted();
  samples_at_connect_ = local_.samples;
  unfit_in_row_ = 0;
  reset_candidate_ = false;
  last_data_mono_ = monotonic_now();
  in_stall_ = false;
  set_state(SessionState::kStreaming);
  if (on_streaming) on_streaming(device_, cfg_.format);
}

// The device restarted while streaming (poll()): the port is still open, so configure it again at once (the
// frames it sends meanwhile are the handshake's to skip). A failure falls back to reconnecting.
bool Session::reconfigure() {
  restart_pending_ = false;
  set_state(SessionState::kConfiguring);
  parser_.reset();
  const DeviceIdentity before = device_;
  const Status configured = handshake();
  device_ = before;  // the same port, never left open: the same device
  publish();
  if (!configured) {
    transport_.close();
    return false;
  }
  started_streaming();
  return true;
}

// ---- streaming --------------------------------------------------------------------------------------------------

namespace {
bool all_finite(const ImuSample& s) noexcept {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(s.acc[a]) || !std::isfinite(s.gyr[a])) return false;
  return true;
}
bool all_finite(const AuxSample& a) noexcept {
  bool ok = std::isfinite(a.temperature_c);
  for (const float q : a.quaternion) ok = ok && std::isfinite(q);
  for (const float m : a.mag) ok = ok && std::isfinite(m);
  return ok;
}
}  // namespace

void Session::process(std::span<const std::uint8_t> bytes, Nanoseconds host_time_ns) noexcept {
  std::size_t n = 0;
  parser_.feed(bytes, host_time_ns, [&](const lpbus::Frame& f) {
    if (f.command != static_cast<std::uint16_t>(lpbus::Command::kGetImuData)) {
      ++local_.other_frames;
      return;
    }
    lpbus::ImuData data;
    if (!lpbus::decode_data(f.payload, cfg_.format, data)) {
      ++local_.decode_errors;
      return;
    }
    Decoded d;
    lpbus::to_sample(data, cfg_.format, cfg_.gyro, d.sample);
    d.with_aux = aux_sink_ != nullptr && lpbus::to_aux(data, d.aux) != 0;
    if (!all_finite(d.sample) || (d.with_aux && !all_finite(d.aux))) {
      ++local_.non_finite;  // NaN/inf float32 bits: a corrupt frame the 16-bit checksum let through, not a value
      return;
    }
    d.sample.host_time_ns = f.host_time_ns;
    if (!cfg_.plausibility_checks) {
      accept(d, n);
      return;
    }
    if (!lpbus::values_in_range(d.sample, cfg_.format)) {
      ++local_.implausible;
      return;
    }
    const lpbus::StreamCheck::Decision v = check_.update(f.sensor_id, data.timestamp_ticks);
    if (v.release_held) accept(held_, n);
    if (v.drop_held || v.drop) ++local_.implausible;
    if (v.deliver) accept(d, n);
    if (v.hold) held_ = d;
  });
  if (n > 0) deliver_chunk(n);
}

// A sample: unwrapped and queued for mapping with the rest of its chunk.
void Session::accept(const Decoded& d, std::size_t& n) noexcept {
  if (n == pending_.size()) {  // cannot happen with 4 KiB chunks (see kMaxChunkSamples); never drop one anyway
    deliver_chunk(n);
    n = 0;
  }
  const lpbus::TickUnwrapper::Result ticks = unwrap_.update(d.sample.sensor_ticks);
  pending_[n++] = PendingSample{d.sample, d.aux, ticks.ticks, ticks.reset, d.with_aux};
}

// The stream ended (hang-up, end of a capture, a reconnect, a stop): the frame StreamCheck holds is a sample when it
// went on from the last one (a gap just before the end), else implausible.
void Session::end_of_stream() noexcept {
  const bool held = check_.holding();
  if (check_.finish()) {
    std::size_t n = 0;
    accept(held_, n);
    deliver_chunk(n);
  } else if (held) {
    ++local_.implausible;
  }
}

// Maps and delivers the first n pending samples (one chunk). Each frame's receipt time is the chunk's; but the
// chunk's last frame was taken after the earlier ones by their sensor-time difference, so an earlier frame arrived
// that much before the chunk's receipt at the latest. The mapper gets that bound: a backlog read in one chunk
// (the first read after connecting, periodic reads) is then period-spaced, not stamped with one receipt time.
// A reset or a step of more than 1 s inside the chunk (not a real step within 4 KiB) starts a new run.
void Session::deliver_chunk(std::size_t n) noexcept {
  constexpr std::int64_t kMaxRunStepNs = 1'000'000'000;
  const Nanoseconds tick_ns = clock_.tick_ns();
  std::int64_t run_last = pending_[n - 1].ticks;
  for (std::size_t j = n; j-- > 0;) {
    PendingSample& p = pending_[j];
    if (j + 1 < n) {
      const std::int64_t step = (pending_[j + 1].ticks - p.ticks) * tick_ns;
      // A frame held over from an earlier chunk (plausibility.hpp) arrived by its own chunk's receipt.
      if (pending_[j + 1].reset || step < 0 || step > kMaxRunStepNs ||
          pending_[j + 1].sample.host_time_ns != p.sample.host_time_ns)
        run_last = p.ticks;
    }
    // Stored in sensor_time_ns until mapped below (the field is overwritten there).
    // (at least 1: a bound of 0 or less would read as "no host clock")
    p.sample.sensor_time_ns = p.sample.host_time_ns > 0
                                  ? std::max<Nanoseconds>(1, p.sample.host_time_ns - (run_last - p.ticks) * tick_ns)
                                  : p.sample.host_time_ns;
  }
  for (std::size_t j = 0; j < n; ++j) {
    ImuSample& s = pending_[j].sample;
    const clock::MappedTime m = clock_.map(pending_[j].ticks, pending_[j].reset, s.sensor_time_ns);
    s.sensor_time_ns = m.sensor_time_ns;
    if (m.gap) {
      s.flags |= kFlagGapBefore;
      ++local_.gaps;
      local_.samples_missing += m.missing;
    }
    if (m.reset) {
      s.flags |= kFlagSensorReset;
      ++local_.sensor_resets;
    }
    // The sequence counts sensor samples: missing ones leave a hole a consumer can see.
    sequence_ += first_sample_ ? 0u : 1u + m.missing;
    first_sample_ = false;
    s.sequence = sequence_;
    if (pending_[j].with_aux) {  // before its sample: the publisher finds it when the corrected sample comes
      AuxSample& aux = pending_[j].aux;
      aux.sequence = s.sequence;
      aux.sensor_time_ns = s.sensor_time_ns;
      if (!aux_sink_->on_aux(aux)) ++local_.aux_overflows;
    }
    ++local_.samples;
    if (!sink_->on_sample(s)) ++local_.ring_overflows;
  }
  last_data_mono_ = monotonic_now();
  in_stall_ = false;
}

bool Session::poll(Nanoseconds deadline_ns) noexcept {
  Nanoseconds now = monotonic_now();
  if (cfg_.read_period_ns > 0 && !in_stall_ && !read_full_) {
    // Periodic reads: sleep to the next wake-up, then take everything that arrived meanwhile.
    sleep_until(std::min(schedule_.next(now), deadline_ns));
    now = monotonic_now();
  }
  const Nanoseconds until = std::min(deadline_ns, now + cfg_.poll_interval_ns);
  const transport::IoResult r = transport_.read(rx_, until);
  read_full_ = r.ok() && r.bytes == rx_.size();
  bool alive = true;
  if (r.ok()) {
    local_.bytes_read += r.bytes;
    if (cfg_.configure && !in_stall_ && r.host_time_ns - last_data_mono_ > cfg_.stall_timeout_ns) {
      // A data-idle period that ended between two of the checks below (they come every poll_interval): one stall.
      in_stall_ = true;
      ++local_.stalls;
    }
    const std::uint64_t resets = local_.sensor_resets, samples = local_.samples, unfit = local_.decode_errors;
    process(std::span<const std::uint8_t>(rx_.data(), r.bytes), r.host_time_ns);
    if (on_chunk) on_chunk(r);
    if (cfg_.configure && device_restarted(resets, samples, unfit)) {
      ++local_.restarts;
      restart_pending_ = true;
      alive = false;  // the port stays open: stream() configures the device again
    }
  } else if (r.status == transport::IoStatus::kEof || r.status == transport::IoStatus::kError) {
    if (r.status == transport::IoStatus::kEof)
      ++local_.hangups;
    else
      ++local_.io_errors;
    transport_.close();
    alive = false;
  }
  if (alive && cfg_.configure) {
    const Nanoseconds idle = monotonic_now() - last_data_mono_;
    if (idle > cfg_.stall_timeout_ns && !in_stall_) {
      in_stall_ = true;
      ++local_.stalls;
    }
    if (idle > cfg_.reconnect_after_ns) {
      transport_.close();  // silent but not hung up (e.g. the device reset into command mode): start over
      alive = false;
    }
  }
  if (!alive) end_of_stream();
  publish();
  return alive;
}

// After a chunk (counters before it given): did the device restart while streaming? Either its counter went back
// after this connect's first sample (a reconnect's own first sample is flagged too: not a restart) and the next
// restart_confirm_frames samples followed on without another reset, or that many data frames in a row did not fit
// the format (it streams its power-up settings). A frame whose timestamp the 16-bit checksum let through damaged is
// two resets close together (away and back): not a restart.
bool Session::device_restarted(std::uint64_t resets_before, std::uint64_t samples_before,
                               std::uint64_t unfit_before) noexcept {
  if (cfg_.restart_confirm_frames <= 0) return false;
  const auto confirm = static_cast<std::uint64_t>(cfg_.restart_confirm_frames);
  const std::uint64_t new_samples = local_.samples - samples_before;
  unfit_in_row_ = new_samples > 0 ? 0 : unfit_in_row_ + (local_.decode_errors - unfit_before);
  if (unfit_in_row_ >= confirm) return true;
  const std::uint64_t new_resets = local_.sensor_resets - resets_before;
  if (new_resets > 0 && samples_before > samples_at_connect_) {
    // a second reset within the confirmation (or two in one chunk): a damaged timestamp, no candidate left
    reset_candidate_ = new_resets == 1 && !reset_candidate_;
    since_reset_ = 0;
    return false;
  }
  if (!reset_candidate_) return false;
  since_reset_ += new_samples;
  if (since_reset_ < confirm) return false;
  reset_candidate_ = false;
  return true;
}

bool Session::reconnect_loop(Nanoseconds end_time_ns) {
  set_state(SessionState::kReconnecting);
  publish();
  const Nanoseconds started = monotonic_now();
  Nanoseconds backoff = cfg_.backoff_initial_ns;
  while (!stop_requested()) {
    if (!wait_for_port(backoff)) break;
    if (end_time_ns > 0 && monotonic_now() >= end_time_ns) break;
    if (connect()) {
      ++local_.reconnects;
      publish();
      return true;
    }
    set_state(SessionState::kReconnecting);
    if (cfg_.give_up_after_ns > 0 && monotonic_now() - started > cfg_.give_up_after_ns) break;
    backoff = std::min(backoff * 2, cfg_.backoff_max_ns);
  }
  return false;
}

// The backoff wait before a reopen. When the port's path is absent (unplugged: the device node or the pty's
// symlink is gone), one stat(2) every path_poll_ns ends the wait as soon as it is back, so a device that reappears
// is reopened within path_poll_ns instead of up to backoff_max_ns later. False: stop requested.
bool Session::wait_for_port(Nanoseconds ns) noexcept {
  const std::string_view name = transport_.name();
  char path[256];
  const bool watch = cfg_.path_poll_ns > 0 && !name.empty() && name.front() == '/' && name.size() < sizeof path;
  struct stat st {};
  if (watch) {
    std::memcpy(path, name.data(), name.size());
    path[name.size()] = '\0';
  }
  if (!watch || ::stat(path, &st) == 0) return wait_unless_stopped(*this, ns);  // present: plain backoff
  const Nanoseconds wake = monotonic_now() + ns;
  for (;;) {
    const Nanoseconds left = wake - monotonic_now();
    if (left <= 0) return !stop_requested();
    if (!wait_unless_stopped(*this, std::min(left, cfg_.path_poll_ns))) return false;
    if (::stat(path, &st) == 0) return true;  // back: reopen now
  }
}

Status Session::run(Nanoseconds end_time_ns) {
  if (Status connected = connect(); !connected) return connected;
  return stream(end_time_ns);
}

Status Session::stream(SampleSink& sink, Nanoseconds end_time_ns) {
  sink_ = &sink;
  return stream(end_time_ns);
}

Status Session::stream(Nanoseconds end_time_ns) {
  for (;;) {
    if (stop_requested() || (end_time_ns > 0 && monotonic_now() >= end_time_ns)) break;
    if (poll(end_time_ns > 0 ? end_time_ns : monotonic_now() + cfg_.poll_interval_ns)) continue;
    if (restart_pending_ && reconfigure()) continue;
    if (!cfg_.reconnect) break;
    if (!reconnect_loop(end_time_ns)) {
      if (!stop_requested() && !(end_time_ns > 0 && monotonic_now() >= end_time_ns)) {
        set_state(SessionState::kFailed);
        publish();
        return fail("gave up reconnecting to " + std::string(transport_.name()));
      }
      break;
    }
  }
  end_of_stream();
  transport_.close();
  set_state(SessionState::kStopped);
  publish();
  return {};
}

}  // namespace imurt::session
