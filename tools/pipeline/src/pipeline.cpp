// Pipeline wiring (pipeline.hpp).
#include "imurt/pipeline/pipeline.hpp"

#include <sched.h>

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

}  // namespace imurt::pipeline
