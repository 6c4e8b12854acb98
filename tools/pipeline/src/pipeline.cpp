// Pipeline wiring (pipeline.hpp).
#include "imurt/pipeline/pipeline.hpp"

#include <sched.h>
#include <signal.h>

#include <cinttypes>
#include <cstdio>
#include <string>
#include <string_view>

namespace imurt::pipeline {

namespace detail {

void add_warning(std::string& warning, std::string more) {
  if (more.empty()) return;
  static constexpr std::string_view kPrefix = "real-time set-up incomplete: ";
  if (!warning.empty() && std::string_view(more).substr(0, kPrefix.size()) == kPrefix) more.erase(0, kPrefix.size());
  warning += (warning.empty() ? "" : "; ") + more;
}

int checked_cpu(int cpu, std::string& warning) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0 || cpu >= CPU_SETSIZE ||
      !CPU_ISSET(static_cast<std::size_t>(cpu), &allowed)) {
    add_warning(warning, "driver thread: CPU " + std::to_string(cpu) + " is not available to this process, not pinned");
    return -1;
  }
  return cpu;
}

}  // namespace detail

template class Pipeline<corrector::CorrectorStage>;
template class InlinePipeline<corrector::CorrectorStage>;

corrector::WireScales wire_scales(const session::SessionConfig& session) noexcept {
  const int gyr_bit = session.gyro == lpbus::GyroSource::kGyrII ? lpbus::kGyrIIRaw : lpbus::kGyrIRaw;
  return corrector::WireScales::lpbus(lpbus::scale16(lpbus::kAccRaw, session.format),
                                      lpbus::scale16(gyr_bit, session.format), session.format.radians);
}

corrector::CorrectorStage make_stage(const ImuPipelineConfig& cfg, const corrector::ImuCalibration& cal) noexcept {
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

namespace {
std::atomic<bool> g_stop{false};
std::atomic<bool> g_reload{false};
static_assert(std::atomic<bool>::is_always_lock_free, "signal handlers may only touch lock-free atomics");
void on_signal(int) {
  g_stop.store(true, std::memory_order_relaxed);
}
void on_reload_signal(int) {
  g_reload.store(true, std::memory_order_relaxed);
}
}  // namespace

void install_stop_signals() noexcept {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR and loops re-check the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_signal_received() noexcept {
  return g_stop.load(std::memory_order_relaxed);
}

void install_reload_signal() noexcept {
  struct sigaction sa {};
  sa.sa_handler = on_reload_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // as for the stop signals: interrupted waits re-check their flags (the driver retries on EINTR)
  sigaction(SIGHUP, &sa, nullptr);
}

bool take_reload_request() noexcept {
  return g_reload.exchange(false, std::memory_order_relaxed);
}

}  // namespace imurt::pipeline
