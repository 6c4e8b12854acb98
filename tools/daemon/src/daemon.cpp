// imurtd's run loop (daemon.hpp).
#include "imurt/daemon/daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "imurt/allan/analysis.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/daemon/json_lines.hpp"
#include "imurt/daemon/local_socket.hpp"
#include "imurt/daemon/rolling_capture.hpp"
#include "imurt/daemon/stamp.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/pipeline/calib_reload.hpp"
#include "imurt/pipeline/online_allan.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/ring/doorbell.hpp"
#include "imurt/ring/spsc_ring.hpp"
#include "imurt/ros2/dds.hpp"
#include "imurt/rt/realtime.hpp"
#include "imurt/text/format.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::daemon {

namespace {

constexpr Nanoseconds kSecond = 1'000'000'000;
constexpr Nanoseconds kRetryPeriod = 2 * kSecond;   // between attempts to open an IMU that is not there
constexpr Nanoseconds kAllanPeriod = 10 * kSecond;  // between live Allan estimates (a fit costs a few ms)
constexpr std::size_t kAllanRing = 16384;
constexpr std::size_t kSocketRing = 4096;
constexpr const char* kAxis[6] = {"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"};

// A published sample as the local socket sends it: aux.flags says which of its aux values were published too.
struct StampedSample {
  ImuSample sample;
  Nanoseconds stamp_ns = 0;
  AuxSample aux{};
};

// The orientation covariance of rt/<ns>/data: a documented constant, not a datasheet figure (the protocol notes give
// no orientation accuracy): 1 deg (1 sigma) about x and y, 2 deg about z (heading leans on the magnetometer).
constexpr double kRollPitchSigmaRad = 1.0 * kDegToRad;
constexpr double kYawSigmaRad = 2.0 * kDegToRad;
constexpr double kRollPitchVariance = kRollPitchSigmaRad * kRollPitchSigmaRad;  // rad^2
constexpr double kYawVariance = kYawSigmaRad * kYawSigmaRad;                    // rad^2
constexpr std::array<double, 9> kOrientationCovariance{kRollPitchVariance, 0, 0, 0, kRollPitchVariance, 0, 0, 0,
                                                       kYawVariance};

// One IMU's writers: data_raw always; data, mag, temperature only when its outputs ask for them.
struct ImuWriters {
  ros2::ImuWriter data_raw;
  std::optional<ros2::ImuWriter> data;
  std::optional<ros2::MagneticFieldWriter> mag;
  std::optional<ros2::TemperatureWriter> temperature;
};

// The transmit-mask bits of the outputs asked for.
std::uint32_t output_mask(const ImuOutputs& o) noexcept {
  std::uint32_t m = 0;
  if (o.quaternion) m |= 1u << lpbus::kQuaternion;
  if (o.mag) m |= 1u << lpbus::kMagCalibrated;
  if (o.mag_raw) m |= 1u << lpbus::kMagRaw;
  if (o.temperature) m |= 1u << lpbus::kTemperature;
  return m;
}

// The AuxFlags an IMU's published aux records must carry.
std::uint32_t needed_aux(const ImuOutputs& o) noexcept {
  return (o.quaternion ? kAuxQuaternion : 0u) | (o.mag || o.mag_raw ? kAuxMag : 0u) |
         (o.temperature ? kAuxTemperature : 0u);
}

void log(const std::string& line) {
  std::fprintf(stderr, "imurtd: %s\n", line.c_str());
  std::fflush(stderr);
}

std::string num(double v) {
  return text::format("%.6g", v);
}

std::string join(const std::vector<std::string>& keys) {
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// One IMU: its pipeline, its publisher thread, its live Allan thread, its calibration.
class ImuUnit {
 public:
  ImuUnit(const ImuConfig& cfg, const ImuWriters& writers, Nanoseconds realtime_offset, bool socket)
      : cfg_(cfg),
        topic_(ros2::dds_topic(cfg.ros_namespace, "data_raw")),
        writers_(writers),
        need_aux_(needed_aux(cfg.outputs)),
        clock_(realtime_offset),
        reloader_(initial_calibration(cfg), corrector::CorrectorKind::kFloat, pipeline::wire_scales(session(cfg))) {
    for (auto& v : variance_) v.store(-1.0, std::memory_order_relaxed);
    if (socket) socket_ring_ = std::make_unique<ring::SpscRing<StampedSample>>(kSocketRing);
    if (cfg.noise) {
      for (std::size_t i = 0; i < 3; ++i) {
        set_variance(i, cfg.noise->gyro[i]);
        set_variance(3 + i, cfg.noise->accel[i]);
      }
      noise_source_ = "configuration (" + cfg.key + ".noise)";
    }
  }
  ~ImuUnit() { stop(); }
  ImuUnit(const ImuUnit&) = delete;
  ImuUnit& operator=(const ImuUnit&) = delete;

  [[nodiscard]] const ImuConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] bool running() const noexcept { return pipe_ != nullptr; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return pipe_ ? pipe_->stats().session.samples : 0; }

  // Control thread: opens and starts the IMU when it is not running and its retry time has come.
  void try_start(Nanoseconds now) {
    if (pipe_ || now < next_attempt_) return;
    next_attempt_ = now + kRetryPeriod;
    pipeline::ImuPipelineConfig pc;
    pc.session = session(cfg_);
    pc.rt.priority = cfg_.rt_priority;
    pc.rt.cpu = cfg_.cpu;
    pc.driver_cpu = cfg_.cpu;
    pc.corrector_thread = cfg_.threads == 1 ? pipeline::CorrectorThread::kDriver : pipeline::CorrectorThread::kRt;
    pc.calibration = reloader_.current().cal;
    pc.aux_capacity = need_aux_ != 0 ? pc.output_capacity : 0;
    transport_ = transport::make_serial_transport(cfg_.port, cfg_.baud);
    transport::Transport* source = transport_.get();
    if (!cfg_.recording.directory.empty()) {
      std::string stem = cfg_.ros_namespace;
      std::replace(stem.begin(), stem.end(), '/', '_');
      recorder_ = std::make_unique<RollingCapture>(*transport_, cfg_.recording, stem);
      source = recorder_.get();
    }
    auto p = std::make_unique<pipeline::ImuPipeline>(*source, pc);
    if (recorder_) {
      p->session().on_streaming = [this](const DeviceIdentity& dev, const lpbus::DataFormat& format) {
        capture::CaptureInfo info;
        info.format = format;
        info.stream_rate_hz = cfg_.rate_hz;
        info.device = dev;
        recorder_->start(info);
      };
    }
    if (const Status s = p->start(); !s) {
      if (s.error().message != error_) log(cfg_.key + " " + cfg_.port + ": " + s.error().message + " (retrying)");
      error_ = s.error().message;
      p.reset();
      recorder_.reset();
      transport_.reset();
      return;
    }
    error_.clear();
    if (!p->realtime_warning().empty()) log(cfg_.key + ": warning: " + p->realtime_warning());
    identity_ = p->session().device();
    log(cfg_.key + " " + cfg_.port + ": " + identity_.model + ", firmware " + identity_.firmware + ", serial " +
        identity_.serial + "; " + std::to_string(cfg_.rate_hz) + " Hz on " + topic_);
    pipe_ = std::move(p);
    if (cfg_.live_allan) {
      allan_ring_ = std::make_unique<ring::SpscRing<ImuSample>>(kAllanRing);
      allan_ = std::make_unique<pipeline::OnlineAllanThread>(*allan_ring_, allan_bell_);
      allan_->start();
      allan_text_.clear();
      for (const char* axis : kAxis) {
        allan_text_.push_back({std::string("allan_") + axis + "_N", "no estimate yet"});
        allan_text_.push_back({std::string("allan_") + axis + "_K", "no estimate yet"});
      }
    }
    publish_stop_.store(false, std::memory_order_relaxed);
    publisher_ = std::thread([this, frame_id = cfg_.frame_id] { publish_loop(frame_id); });
  }

  // Control thread: stops the pipeline (its RT loop drains into the output ring), then the publisher once it has
  // written everything, then the Allan thread.
  void stop() {
    if (!pipe_) return;
    pipe_->stop();
    publish_stop_.store(true, std::memory_order_release);
    pipe_->output_bell().ring();
    if (publisher_.joinable()) publisher_.join();
    if (allan_) allan_->stop();
  }

  // Control thread: the samples published since the last call, as the local socket's lines.
  void socket_lines(std::string& out) {
    if (!socket_ring_) return;
    StampedSample ss;
    ImuLine l;
    l.ros_namespace = cfg_.ros_namespace;
    while (socket_ring_->try_pop(ss)) {
      l.seq = ss.sample.sequence;
      l.stamp_ns = ss.stamp_ns;
      for (std::size_t i = 0; i < 3; ++i) {
        l.gyr[i] = ss.sample.gyr[i];
        l.acc[i] = ss.sample.acc[i];
      }
      const AuxSample& a = ss.aux;
      l.quat.reset();
      l.mag.reset();
      l.temperature_c.reset();
      if ((a.flags & kAuxQuaternion) != 0)
        l.quat = {a.quaternion[0], a.quaternion[1], a.quaternion[2], a.quaternion[3]};
      if ((a.flags & kAuxMag) != 0) l.mag = {a.mag[0], a.mag[1], a.mag[2]};
      if ((a.flags & kAuxTemperature) != 0) l.temperature_c = a.temperature_c;
      out += format_imu_line(l);
    }
  }

  // Control thread: whether local socket clients are connected (samples go to the socket ring only then).
  void set_socket_clients(bool any) noexcept { socket_clients_.store(any, std::memory_order_relaxed); }

  // Control thread (SIGHUP): re-reads the calibration file, or loads `path` when the configuration now names
  // another one (empty: back to the identity). A refused file changes nothing.
  void reload(const std::string& path) {
    const pipeline::ReloadResult r = reloader_.reload_from(path);
    if (r.status == pipeline::ReloadStatus::kReloaded) {
      if (pipe_) pipe_->publish_calibration(reloader_.current().cal);
      cfg_.calibration = path;
    }
    const char* what = r.status == pipeline::ReloadStatus::kRejected ? "error: " : "";
    log(cfg_.key + ": " + what + r.message);
  }
  void reload() { reload(cfg_.calibration); }

  // Control thread (SIGHUP with a configuration file; next is this IMU's entry, matched by namespace): applies what
  // needs no restart (calibration, noise, frame id) from one sample to the next and keeps the running values of
  // the rest, listed in the diagnostics' restart_pending until the daemon restarts.
  void apply(const ImuConfig& next) {
    cfg_.key = next.key;
    reload(next.calibration);
    if (next.frame_id != cfg_.frame_id) {
      {
        const std::lock_guard<std::mutex> lock(frame_mutex_);
        next_frame_id_ = next.frame_id;
      }
      frame_changed_.store(true, std::memory_order_release);
      log(cfg_.key + ": frame_id " + cfg_.frame_id + " -> " + next.frame_id);
      cfg_.frame_id = next.frame_id;
    }
    if (!same_noise(cfg_.noise, next.noise)) {
      cfg_.noise = next.noise;
      if (cfg_.noise) {
        for (std::size_t i = 0; i < 3; ++i) {
          set_variance(i, cfg_.noise->gyro[i]);
          set_variance(3 + i, cfg_.noise->accel[i]);
        }
        noise_source_ = "configuration (" + cfg_.key + ".noise)";
      } else {  // from the live Allan N once determinable (update_allan), "unknown" until then
        for (auto& v : variance_) v.store(-1.0, std::memory_order_relaxed);
        noise_source_.clear();
      }
      log(cfg_.key + ": noise densities changed: covariances now from " +
          (noise_source_.empty() ? std::string("the live Allan N once determinable") : noise_source_));
    }
    restart_pending_ = keys_needing_restart(cfg_, next);
    if (!restart_pending_.empty())
      log(cfg_.key + ": warning: " + join(restart_pending_) +
          " changed: needs a restart of imurtd (the running values stay until then)");
  }

  // Control thread, every few seconds: the live Allan estimate, and the covariances from it when the configuration
  // gives none.
  void update_allan() {
    if (!allan_) return;
    const allan::AllanResult est = allan_->estimate(cfg_.rate_hz);
    allan_text_.clear();
    bool all_n = true;
    std::array<double, 6> n{};
    for (std::size_t a = 0; a < 6; ++a) {
      const allan::ParamEstimate& pn = est.fits[a].p[allan::kTermN];
      const allan::ParamEstimate& pk = est.fits[a].p[allan::kTermK];
      const char* unit = a < 3 ? "rad/s/sqrt(Hz)" : "m/s^2/sqrt(Hz)";
      const char* kunit = a < 3 ? "rad/s^2/sqrt(Hz)" : "m/s^3/sqrt(Hz)";
      allan_text_.push_back({std::string("allan_") + kAxis[a] + "_N",
                             pn.determinable ? num(pn.value) + " [" + num(pn.lo) + ", " + num(pn.hi) + "] " + unit
                                             : "not determinable yet"});
      allan_text_.push_back({std::string("allan_") + kAxis[a] + "_K",
                             pk.determinable ? num(pk.value) + " [" + num(pk.lo) + ", " + num(pk.hi) + "] " + kunit
                                             : "not determinable yet"});
      all_n = all_n && pn.determinable && pn.value > 0;
      n[a] = pn.value;
    }
    allan_samples_ = est.samples;
    if (!cfg_.noise && all_n) {
      for (std::size_t a = 0; a < 6; ++a) set_variance(a, n[a]);
      noise_source_ = "live Allan N after " + std::to_string(est.samples) + " samples";
    }
  }

  // Control thread, 1 Hz: one DiagnosticStatus.
  ros2::DiagnosticStatus diagnostics(Nanoseconds now) {
    ros2::DiagnosticStatus d;
    d.name = "imurtd: " + cfg_.key + " " + ros2::dds_topic(cfg_.ros_namespace, "").substr(3);
    d.hardware_id = identity_.empty() ? cfg_.port : identity_.hardware_id();
    auto kv = [&](std::string k, std::string v) { d.values.push_back({std::move(k), std::move(v)}); };
    kv("port", cfg_.port);
    kv("topic", topic_);
    std::string more;
    for (const auto& [on, name] :
         {std::pair{writers_.data.has_value(), "data"}, std::pair{writers_.mag.has_value(), "mag"},
          std::pair{writers_.temperature.has_value(), "temperature"}})
      if (on) more += (more.empty() ? "" : " ") + ros2::dds_topic(cfg_.ros_namespace, name);
    kv("aux_topics", more.empty() ? "none" : more);
    kv("frame_id", cfg_.frame_id);
    kv("configured_rate_hz", std::to_string(cfg_.rate_hz));
    const pipeline::LoadedCalibration& cal = reloader_.current();
    kv("calibration_file", cal.path.empty() ? "none (identity)" : cal.path);
    kv("calibration_date", cal.date);
    kv("calibration_loaded_at", cal.loaded_at);
    kv("calibration_age_days", calibration_age_days(cal.date));
    kv("calib_reloads_ok", std::to_string(reloader_.reloads_ok()));
    kv("calib_reloads_rejected", std::to_string(reloader_.reloads_rejected()));
    kv("recording", recorder_ ? recorder_->status() : std::string("off"));
    kv("restart_pending", restart_pending_.empty() ? std::string("none") : join(restart_pending_));
    kv("covariance_source", noise_source_.empty() ? "unknown (covariance[0] = -1)" : noise_source_);
    if (!pipe_) {
      d.level = ros2::Level::kError;
      d.message = "not connected: " + error_;
      return d;
    }
    const pipeline::ImuPipelineStats st = pipe_->stats();
    const PublisherCounters pub = counters_.snapshot();
    const double dt = prev_time_ > 0 ? static_cast<double>(now - prev_time_) / 1e9 : 0;
    const std::uint64_t new_samples = st.session.samples - prev_samples_;
    const double rate = dt > 0 ? static_cast<double>(new_samples) / dt : 0;
    const std::uint64_t drops =
        st.output_dropped + st.session.ring_overflows + pub.publish_failed + pub.aux_publish_failed + pub.aux_missing;
    const std::uint64_t new_drops = drops - prev_drops_;
    prev_time_ = now;
    prev_samples_ = st.session.samples;
    prev_drops_ = drops;
    kv("rate_hz", num(rate));
    kv("state", session::to_string(st.session.state));
    for_each_counter(st.session,
                     [&](const CounterInfo& c, std::uint64_t v) { kv(std::string(c.name), std::to_string(v)); });
    const pipeline::PipelineCounters& own = st;
    for_each_counter(own, [&](const CounterInfo& c, std::uint64_t v) { kv(std::string(c.name), std::to_string(v)); });
    for_each_counter(
        st.rt, [&](const CounterInfo& c, std::uint64_t v) { kv("rt_" + std::string(c.name), std::to_string(v)); });
    for_each_counter(pub, [&](const CounterInfo& c, std::uint64_t v) { kv(std::string(c.name), std::to_string(v)); });
    if (allan_) {
      for_each_counter(allan_->counters(), [&](const CounterInfo& c, std::uint64_t v) {
        kv("allan_" + std::string(c.name), std::to_string(v));
      });
      for (const ros2::KeyValue& a : allan_text_) d.values.push_back(a);
    }
    if (pipe_->finished()) {
      d.level = ros2::Level::kError;
      d.message = "stream ended: " + pipe_->error();
    } else if (st.session.state != session::SessionState::kStreaming) {
      d.level = ros2::Level::kError;
      d.message = std::string("device ") + session::to_string(st.session.state);
    } else if (new_samples == 0) {
      d.level = ros2::Level::kStale;
      d.message = "no data in the last " + num(dt) + " s";
    } else if (new_drops > 0) {
      d.level = ros2::Level::kWarn;
      d.message = std::to_string(new_drops) + " samples dropped in the last " + num(dt) + " s";
    } else if (noise_source_.empty()) {
      d.level = ros2::Level::kWarn;
      d.message = "noise unknown: covariance[0] = -1 until the live Allan N is determinable (or configure " +
                  (cfg_.key.rfind("imus[", 0) == 0 ? cfg_.key + ".noise" : std::string("noise in a --config file")) +
                  ")";
    } else {
      d.level = ros2::Level::kOk;
      d.message = "streaming at " + num(rate) + " Hz";
    }
    return d;
  }

 private:
  static session::SessionConfig session(const ImuConfig& cfg) {
    session::SessionConfig s;
    s.stream_rate_hz = cfg.rate_hz;
    s.baud = cfg.baud;
    s.read_period_ns = static_cast<Nanoseconds>(cfg.read_period_ms) * 1'000'000;
    s.format.mask = session::kDefaultMask | output_mask(cfg.outputs);
    s.verify_mask = cfg.outputs.any();  // an output asked for that the device does not stream fails the start
    return s;
  }
  static pipeline::LoadedCalibration initial_calibration(const ImuConfig& cfg) {
    pipeline::LoadedCalibration l;
    if (!cfg.calibration.empty()) {
      // validated with the configuration; a file changed since then is reported and the identity used until SIGHUP
      auto loaded = pipeline::load_calibration_for(cfg.calibration, corrector::CorrectorKind::kFloat,
                                                   pipeline::wire_scales(session(cfg)));
      if (loaded) return std::move(*loaded);
      log(cfg.key + ": error: " + loaded.error().message + " (identity until a reload succeeds)");
      l.path = cfg.calibration;
    }
    l.loaded_at = calib_file::utc_now_iso8601();
    return l;
  }
  static std::string calibration_age_days(const std::string& date) {
    std::tm tm{};
    if (date.empty() || ::strptime(date.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm) == nullptr) return "unknown";
    const double age = std::difftime(std::time(nullptr), ::timegm(&tm)) / 86400.0;
    return text::format("%.1f", age);
  }
  // Per-sample variance of axis a: N^2 x rate (the discrete white noise of N at the sample interval).
  void set_variance(std::size_t a, double density) noexcept {
    variance_[a].store(density * density * static_cast<double>(cfg_.rate_hz), std::memory_order_relaxed);
  }

  // Publisher thread: data, mag, temperature for one staged sample and its aux record (same stamp as data_raw's).
  // Returns what was published (AuxFlags), for the local socket.
  std::uint32_t publish_aux(const AuxSample& a, const ros2::ImuMessage& raw, PublisherCounters& c) noexcept {
    std::uint32_t done = 0;
    auto count = [&c](bool ok, std::uint64_t& published) { ++(ok ? published : c.aux_publish_failed); };
    if (writers_.data) {
      const double w = a.quaternion[0], x = a.quaternion[1], y = a.quaternion[2], z = a.quaternion[3];
      const double n = std::sqrt(w * w + x * x + y * y + z * z);
      if (n > 0.5) {  // the wire's quaternion is unit up to its precision; anything else is not a rotation
        ros2::ImuMessage d = raw;
        d.orientation = {x / n, y / n, z / n, w / n};
        d.orientation_covariance = kOrientationCovariance;
        count(writers_.data->write(d), c.data_published);
        done |= kAuxQuaternion;
      } else {
        ++c.aux_missing;
      }
    }
    if (writers_.mag) {
      ros2::MagneticFieldMessage m;
      m.stamp_ns = raw.stamp_ns;
      m.frame_id = raw.frame_id;
      for (std::size_t i = 0; i < 3; ++i) m.magnetic_field[i] = a.mag[i];
      count(writers_.mag->write(m), c.mag_published);
      done |= kAuxMag;
    }
    if (writers_.temperature) {
      ros2::TemperatureMessage t;
      t.stamp_ns = raw.stamp_ns;
      t.frame_id = raw.frame_id;
      t.temperature = a.temperature_c;
      count(writers_.temperature->write(t), c.temperature_published);
      done |= kAuxTemperature;
    }
    return done;
  }

  // Publisher thread: the output ring's one consumer (and the aux ring's, when the IMU has aux topics).
  // frame_id: the header's frame id at start; SIGHUP's changes arrive through next_frame_id_.
  void publish_loop(std::string frame_id) {
    rt::name_current_thread("imurtd-publish");
    ring::SpscRing<ImuSample>& out = pipe_->output();
    ring::Doorbell& bell = pipe_->output_bell();
    std::optional<pipeline::AuxPairer> pairer;
    if (pipe_->aux() != nullptr) pairer.emplace(*pipe_->aux());
    ros2::ImuMessage m;
    m.frame_id = &frame_id;
    PublisherCounters c;
    ImuSample s;
    for (;;) {
      if (frame_changed_.exchange(false, std::memory_order_acquire)) {
        const std::lock_guard<std::mutex> lock(frame_mutex_);
        frame_id = next_frame_id_;
      }
      const std::uint32_t seen = bell.epoch();
      bool any = false;
      while (out.try_pop(s)) {
        any = true;
        m.stamp_ns = clock_.stamp(s.sensor_time_ns);
        for (std::size_t i = 0; i < 3; ++i) {
          m.angular_velocity[i] = s.gyr[i];
          m.linear_acceleration[i] = s.acc[i];
          m.angular_velocity_covariance[4 * i] = variance_[i].load(std::memory_order_relaxed);
          m.linear_acceleration_covariance[4 * i] = variance_[3 + i].load(std::memory_order_relaxed);
        }
        // Unknown noise: "no estimate" by REP-145's convention ([0] = -1, the rest 0), never a zero matrix.
        if (m.angular_velocity_covariance[0] < 0) m.angular_velocity_covariance = {-1, 0, 0, 0, 0, 0, 0, 0, 0};
        if (m.linear_acceleration_covariance[0] < 0) m.linear_acceleration_covariance = {-1, 0, 0, 0, 0, 0, 0, 0, 0};
        if (writers_.data_raw.write(m)) {
          ++c.published;
        } else {
          ++c.publish_failed;
        }
        StampedSample ss{s, m.stamp_ns, {}};
        if (pairer) {
          const AuxSample* a = pairer->match(s.sequence);
          if (a != nullptr && (a->flags & need_aux_) == need_aux_) {
            ss.aux = *a;
            ss.aux.flags = publish_aux(*a, m, c);
          } else {
            ++c.aux_missing;  // never zeros instead: nothing on data/mag/temperature for this sample
          }
        }
        // The Allan thread is not rung: it drains its ring on its own idle period (50 ms), not 500 times a second.
        if (allan_ring_ && !allan_ring_->try_push(s)) ++c.allan_dropped;
        if (socket_ring_ && socket_clients_.load(std::memory_order_relaxed) && !socket_ring_->try_push(ss))
          ++c.socket_dropped;
      }
      if (any) {
        c.stamps_clamped = clock_.clamped();
        if (pairer) c.aux_discarded = pairer->discarded();
        counters_.publish(c);
        continue;
      }
      if (publish_stop_.load(std::memory_order_acquire)) break;  // the pipeline has stopped and the ring is empty
      (void)bell.wait_for(seen, std::chrono::milliseconds(50));
    }
  }

  ImuConfig cfg_;
  std::string topic_;
  ImuWriters writers_;
  std::uint32_t need_aux_ = 0;  // AuxFlags every published aux record carries (0: no aux topics)
  StampClock clock_;            // publisher thread
  pipeline::CalibrationReloader reloader_;
  std::array<std::atomic<double>, 6> variance_{};  // gyro x,y,z, accel x,y,z; < 0: unknown
  std::string noise_source_;                       // control thread
  std::unique_ptr<transport::Transport> transport_;
  std::unique_ptr<RollingCapture> recorder_;  // between transport_ and the pipeline, when recording
  std::unique_ptr<pipeline::ImuPipeline> pipe_;
  std::unique_ptr<ring::SpscRing<ImuSample>> allan_ring_;
  ring::Doorbell allan_bell_;
  std::unique_ptr<pipeline::OnlineAllanThread> allan_;
  std::unique_ptr<ring::SpscRing<StampedSample>> socket_ring_;  // publisher thread -> control thread
  std::vector<ros2::KeyValue> allan_text_;
  std::uint64_t allan_samples_ = 0;
  std::thread publisher_;
  std::atomic<bool> publish_stop_{false};
  std::atomic<bool> socket_clients_{false};
  std::mutex frame_mutex_;  // guards next_frame_id_ (control thread -> publisher thread)
  std::string next_frame_id_;
  std::atomic<bool> frame_changed_{false};
  std::vector<std::string> restart_pending_;  // control thread: keys SIGHUP could not apply
  PublishedCounters<PublisherCounters> counters_;
  DeviceIdentity identity_;
  std::string error_;
  Nanoseconds next_attempt_ = 0;
  Nanoseconds prev_time_ = 0;
  std::uint64_t prev_samples_ = 0, prev_drops_ = 0;
};

struct ConfigReloads {
  std::uint64_t ok = 0, rejected = 0;
};

// Control thread, SIGHUP with a configuration file: a file that does not validate changes nothing (not even the
// calibrations: the user is told and fixes it); a valid one is applied IMU by IMU, matched by namespace (the ROS
// identity), what needs a restart named.
void reload_configuration(const DaemonConfig& running, Expected<DaemonConfig> next,
                          const std::vector<std::unique_ptr<ImuUnit>>& units, ConfigReloads& reloads) {
  if (!next) {
    ++reloads.rejected;
    log("SIGHUP: error: " + next.error().message + " (nothing applied: the running configuration stays)");
    return;
  }
  ++reloads.ok;
  log("SIGHUP: re-read " + next->source);
  auto identity = [](const ImuConfig& imu) { return ros2::dds_topic(imu.ros_namespace, ""); };
  std::vector<bool> matched(next->imus.size(), false);
  for (const auto& u : units) {
    const auto it = std::find_if(next->imus.begin(), next->imus.end(),
                                 [&](const ImuConfig& imu) { return identity(imu) == identity(u->config()); });
    if (it == next->imus.end()) {
      log(u->config().key + " (namespace " + u->config().ros_namespace +
          "): warning: no longer configured: needs a restart of imurtd to stop it (it streams on)");
      continue;
    }
    matched[static_cast<std::size_t>(it - next->imus.begin())] = true;
    u->apply(*it);
  }
  for (std::size_t i = 0; i < next->imus.size(); ++i) {
    if (!matched[i])
      log(next->imus[i].key + " (namespace " + next->imus[i].ros_namespace +
          "): warning: new in the configuration: needs a restart of imurtd to start it");
  }
  if (const auto keys = keys_needing_restart(running, *next); !keys.empty())
    log("warning: " + join(keys) + " changed: needs a restart of imurtd (the running values stay until then)");
}

}  // namespace

Status run(const DaemonConfig& cfg, const RunHooks& hooks) {
  auto participant = ros2::Participant::create(cfg.dds);
  if (!participant) return fail(participant.error());
  ros2::Participant& dds = **participant;
  auto diag_writer = dds.diagnostics_writer();
  if (!diag_writer) return fail(diag_writer.error());
  log("DDS domain " + std::to_string(dds.domain()) + ", network " + dds.network());
  LocalSocket socket;
  bool socket_on = false;
  if (!cfg.socket_path.empty()) {
    const Status s = socket.open(cfg.socket_path);
    socket_on = s.has_value();
    log(socket_on ? "local socket " + cfg.socket_path
                  : "warning: " + s.error().message + ": no local socket (set socket: in the configuration)");
  }
  const Nanoseconds offset = realtime_offset_now();
  std::vector<std::unique_ptr<ImuUnit>> units;
  for (const ImuConfig& imu : cfg.imus) {
    auto w = dds.imu_writer(ros2::dds_topic(imu.ros_namespace, "data_raw"));
    if (!w) return fail(w.error());
    ImuWriters writers{*w, {}, {}, {}};
    // The aux topics exist only when asked for (and the device is then required to stream them).
    if (imu.outputs.quaternion) {
      auto d = dds.imu_writer(ros2::dds_topic(imu.ros_namespace, "data"));
      if (!d) return fail(d.error());
      writers.data = *d;
    }
    if (imu.outputs.mag || imu.outputs.mag_raw) {
      auto d = dds.magnetic_field_writer(ros2::dds_topic(imu.ros_namespace, "mag"));
      if (!d) return fail(d.error());
      writers.mag = *d;
    }
    if (imu.outputs.temperature) {
      auto d = dds.temperature_writer(ros2::dds_topic(imu.ros_namespace, "temperature"));
      if (!d) return fail(d.error());
      writers.temperature = *d;
    }
    units.push_back(std::make_unique<ImuUnit>(imu, writers, offset, socket_on));
  }
  std::uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  bool ready = false;
  ConfigReloads reloads;
  std::vector<std::uint64_t> seen(units.size(), 0);
  Nanoseconds next_diag = monotonic_now() + kSecond;
  Nanoseconds next_allan = monotonic_now() + kAllanPeriod;
  while (!hooks.stop->load(std::memory_order_relaxed)) {
    const Nanoseconds now = monotonic_now();
    for (auto& u : units) u->try_start(now);
    if (hooks.take_reload && hooks.take_reload()) {
      if (hooks.reload_config) {
        reload_configuration(cfg, hooks.reload_config(), units, reloads);
      } else {
        for (auto& u : units) u->reload();
      }
    }
    if (!ready) {
      for (auto& u : units) ready = ready || u->samples() > 0;
      if (ready) (void)sd_notify(0, "READY=1\nSTATUS=streaming");  // no systemd: nothing to tell
    }
    std::string lines;
    for (auto& u : units) {
      u->set_socket_clients(socket.clients() > 0);
      u->socket_lines(lines);
    }
    if (now >= next_allan) {
      next_allan = now + kAllanPeriod;
      for (auto& u : units) u->update_allan();
    }
    if (now >= next_diag) {
      next_diag += kSecond;
      if (next_diag < now) next_diag = now + kSecond;
      std::vector<ros2::DiagnosticStatus> status;
      bool flowing = false;
      std::string summary;
      for (std::size_t i = 0; i < units.size(); ++i) {
        status.push_back(units[i]->diagnostics(now));
        if (hooks.reload_config) {
          status.back().values.push_back({"config_reloads_ok", std::to_string(reloads.ok)});
          status.back().values.push_back({"config_reloads_rejected", std::to_string(reloads.rejected)});
        }
        lines += format_diag_line(units[i]->config().ros_namespace, status.back());
        const std::uint64_t n = units[i]->samples();
        flowing = flowing || n > seen[i];
        seen[i] = n;
        summary += (i ? "; " : "") + units[i]->config().ros_namespace + " " + ros2::to_string(status.back().level) +
                   " " + status.back().message;
      }
      if (const Status s = diag_writer->write(realtime_offset_now() + now, status); !s) log(s.error().message);
      // The watchdog is fed only while samples arrive: a daemon whose every IMU went silent gets restarted.
      const std::string note = "STATUS=" + summary + (watchdog && flowing ? "\nWATCHDOG=1" : "");
      (void)sd_notify(0, note.c_str());
    }
    socket.broadcast(lines);  // also accepts new clients and flushes what the slow ones have pending
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  (void)sd_notify(0, "STOPPING=1");
  for (auto& u : units) u->stop();
  log("stopped");
  return {};
}

}  // namespace imurt::daemon
