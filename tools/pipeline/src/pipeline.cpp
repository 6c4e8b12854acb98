// Pipeline wiring (pipeline.hpp).
#include "imurt/pipeline/pipeline.hpp"

#include <sched.h>

#include <cinttypes>
#include <cstdio>
#include <string>
#include <string_view>

namespace imurt::pipeline {

namespace {
// Appends one more clause to a one-line warning (enter_realtime()'s prefix is kept once).
void add_warning(std::string& warning, std::string more) {
  if (more.empty()) return;
  static constexpr std::string_view kPrefix = "real-time set-up incomplete: ";
  if (!warning.empty() && std::string_view(more).substr(0, kPrefix.size()) == kPrefix) more.erase(0, kPrefix.size());
  warning += (warning.empty() ? "" : "; ") + more;
}
}  // namespace

Pipeline::Pipeline(transport::Transport& transport, const PipelineConfig& cfg)
    : cfg_(cfg),
      raw_(cfg.raw_capacity),
      output_(cfg.output_capacity),
      session_(transport, cfg.session, *this),
      loop_(raw_, raw_bell_, make_stage(cfg, cfg.calibration), cfg.rt) {
  loop_.add_consumer(output_, &output_bell_);
}

Pipeline::~Pipeline() {
  stop();
}

bool Pipeline::on_sample(const ImuSample& s) noexcept {
  if (cfg_.corrector_thread == CorrectorThread::kDriver) {
    loop_.process_inline(s);  // a full output ring counts its own drop, as in the RT thread
    return true;
  }
  if (!raw_.try_push(s)) return false;  // counted by the session (ring_overflows) and the ring (dropped)
  raw_bell_.ring();
  return true;
}

session::SessionResult Pipeline::start(Nanoseconds end_time_ns) {
  const bool one_thread = cfg_.corrector_thread == CorrectorThread::kDriver;
  // The RT loop first: its set-up (mlockall, stack prefault) takes tens of ms, which must not sit between the
  // handshake and the first read (the samples would arrive in one late burst). One thread: the memory is locked
  // here (process-wide), the driver thread's own set-up (priority, pinning, stack) is quick.
  rt_warning_.clear();
  if (one_thread) {
    rt::RealtimeOptions lock_only = cfg_.rt.realtime;
    lock_only.stack_prefault_bytes = 0;
    if (lock_only.lock_memory) rt_warning_ = rt::enter_realtime(0, -1, lock_only).warning;
  } else {
    rt_warning_ = loop_.start().warning;
  }
  if (cfg_.driver_cpu >= 0) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0 || cfg_.driver_cpu >= CPU_SETSIZE ||
        !CPU_ISSET(static_cast<std::size_t>(cfg_.driver_cpu), &allowed)) {
      add_warning(rt_warning_, "driver thread: CPU " + std::to_string(cfg_.driver_cpu) +
                                   " is not available to this process, not pinned");
      cfg_.driver_cpu = -1;
    }
  }
  started_ = true;
  session::SessionResult r = session_.connect();
  if (!r.ok) {
    loop_.stop();
    started_ = false;
    return r;
  }
  finished_.store(false, std::memory_order_relaxed);
  // A member, not a local: the driver thread may still be inside set_value() when start() has its result.
  driver_setup_ = std::promise<rt::RealtimeStatus>();
  std::future<rt::RealtimeStatus> driver_status = driver_setup_.get_future();
  driver_ = std::thread([this, end_time_ns, one_thread] {
    if (one_thread) {
      rt::RealtimeOptions no_lock = cfg_.rt.realtime;
      no_lock.lock_memory = false;  // done by start()
      const int cpu = cfg_.driver_cpu >= 0 ? cfg_.driver_cpu : cfg_.rt.cpu;
      driver_setup_.set_value(rt::enter_realtime(cfg_.rt.priority, cpu, no_lock));
      if (cfg_.rt.on_loop_enter != nullptr) cfg_.rt.on_loop_enter(cfg_.rt.hook_ctx);
    } else {
      if (cfg_.driver_cpu >= 0) rt::pin_current_thread(cfg_.driver_cpu);  // refusal: reported by rt.cpu's pinning
      driver_setup_.set_value({});
    }
    const session::SessionResult res = session_.stream(end_time_ns);
    if (one_thread && cfg_.rt.on_loop_exit != nullptr) cfg_.rt.on_loop_exit(cfg_.rt.hook_ctx);
    if (!res.ok) error_ = res.error;
    finished_.store(true, std::memory_order_release);
    output_bell_.ring();  // wake a consumer waiting for samples so it sees finished()
  });
  add_warning(rt_warning_, driver_status.get().warning);  // before start() returns, like the RT loop's
  return r;
}

void Pipeline::stop() {
  if (!started_) return;
  session_.request_stop();
  if (driver_.joinable()) driver_.join();
  loop_.stop();  // drains what the driver pushed
  started_ = false;
}

std::string Pipeline::error() const {
  if (!finished()) return {};
  return error_;
}

ThreadCpu Pipeline::thread_cpu() noexcept {
  ThreadCpu c;
  if (driver_.joinable()) c.driver_ns = rt::thread_cpu_ns(driver_.native_handle());
  c.rt_ns = cfg_.corrector_thread == CorrectorThread::kDriver ? 0 : loop_.thread_cpu_ns();
  return c;
}

PipelineStats Pipeline::stats() const noexcept {
  PipelineStats s;
  s.session = session_.stats();
  s.rt = loop_.stats();
  s.raw_dropped = raw_.dropped();
  s.output_dropped = output_.dropped();
  return s;
}

InlinePipeline::InlinePipeline(transport::Transport& transport, const PipelineConfig& cfg,
                               std::function<void(const ImuSample&)> consumer)
    : corrector_(make_stage(cfg, cfg.calibration)),
      consumer_(std::move(consumer)),
      session_(transport, cfg.session, *this) {}

bool InlinePipeline::on_sample(const ImuSample& raw) noexcept {
  ImuSample s = raw;
  corrector_(s);
  consumer_(s);
  return true;
}

corrector::WireScales wire_scales(const session::SessionConfig& session) noexcept {
  const int gyr_bit = session.gyro == lpbus::GyroSource::kGyrII ? lpbus::kGyrIIRaw : lpbus::kGyrIRaw;
  return corrector::WireScales::lpbus(lpbus::scale16(lpbus::kAccRaw, session.format),
                                  lpbus::scale16(gyr_bit, session.format), session.format.radians);
}

corrector::CorrectorStage make_stage(const PipelineConfig& cfg, const corrector::ImuCalibration& cal) noexcept {
  return corrector::CorrectorStage(cal, cfg.corrector, wire_scales(cfg.session));
}

std::size_t format_euroc_line(const ImuSample& s, char* buf, std::size_t size) noexcept {
  const int n =
      std::snprintf(buf, size, "%" PRId64 ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", s.sensor_time_ns,
                    static_cast<double>(s.gyr[0]), static_cast<double>(s.gyr[1]), static_cast<double>(s.gyr[2]),
                    static_cast<double>(s.acc[0]), static_cast<double>(s.acc[1]), static_cast<double>(s.acc[2]));
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < size ? static_cast<std::size_t>(n) : size - 1;
}

}  // namespace imurt::pipeline
