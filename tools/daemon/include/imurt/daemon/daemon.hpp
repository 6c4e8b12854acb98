// imurtd's run loop (docs/daemon.md): one ImuPipeline per configured IMU (driver -> RT corrector -> output ring), a
// publisher thread per IMU that drains that ring into DDS (the RT thread never touches DDS; a slow DDS costs dropped
// publications, counted, never an RT overrun), live Allan statistics per IMU, and the control thread (the caller's):
// start-up and retries of IMUs that are not there (one failing never stops another), diagnostics at 1 Hz, SIGHUP
// calibration reloads, the local socket's JSON lines, the systemd notifications (READY after the first sample,
// WATCHDOG while data flows, STATUS).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "imurt/core/counters.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/daemon/config.hpp"

namespace imurt::daemon {

/// A publisher thread's counters (meanings: kPublisherCounters).
struct PublisherCounters {
  std::uint64_t published = 0;
  std::uint64_t publish_failed = 0;
  std::uint64_t allan_dropped = 0;
  std::uint64_t stamps_clamped = 0;
  std::uint64_t socket_dropped = 0;
  std::uint64_t data_published = 0;
  std::uint64_t mag_published = 0;
  std::uint64_t temperature_published = 0;
  std::uint64_t aux_publish_failed = 0;
  std::uint64_t aux_missing = 0;
  std::uint64_t aux_discarded = 0;
};

inline constexpr auto kPublisherCounters = std::to_array<Counter<PublisherCounters>>({
    {&PublisherCounters::published, "published", "samples", "samples written to DDS (rt/<ns>/data_raw)"},
    {&PublisherCounters::publish_failed, "publish_failed", "samples",
     "samples DDS refused (dropped publications; the output ring's overflows are output_dropped)"},
    {&PublisherCounters::allan_dropped, "allan_dropped", "samples", "samples the live Allan ring refused"},
    {&PublisherCounters::stamps_clamped, "stamps_clamped", "samples",
     "stamps moved forward by 1 ns to never go backwards (sensor reset, reconnect)"},
    {&PublisherCounters::socket_dropped, "socket_dropped", "samples",
     "samples the local socket's ring refused (the control thread fell behind)"},
    {&PublisherCounters::data_published, "data_published", "samples",
     "samples written to rt/<ns>/data (orientation; outputs: quaternion)"},
    {&PublisherCounters::mag_published, "mag_published", "samples",
     "samples written to rt/<ns>/mag (outputs: mag or mag_raw)"},
    {&PublisherCounters::temperature_published, "temperature_published", "samples",
     "samples written to rt/<ns>/temperature (outputs: temperature)"},
    {&PublisherCounters::aux_publish_failed, "aux_publish_failed", "samples",
     "data/mag/temperature samples DDS refused (dropped publications)"},
    {&PublisherCounters::aux_missing, "aux_missing", "samples",
     "samples published on data_raw without their quaternion/mag/temperature record (aux ring overflow: no "
     "data/mag/temperature message), or with a quaternion that is no rotation (norm < 0.5: no data message)"},
    {&PublisherCounters::aux_discarded, "aux_discarded", "samples",
     "quaternion/mag/temperature records whose sample never reached the publisher (dropped in the raw or output ring)"},
});
constexpr const auto& counter_table(const PublisherCounters*) noexcept {
  return kPublisherCounters;
}

struct RunHooks {
  const std::atomic<bool>* stop = nullptr;  ///< set: stop every IMU, flush, return
  std::function<bool()> take_reload;        ///< true once per SIGHUP: reload every IMU's calibration
  /// Set (imurtd --config FILE): SIGHUP re-reads the configuration with this and applies what needs no restart
  /// (each IMU's calibration, noise and frame_id); unset: SIGHUP re-reads the calibration files only.
  std::function<Expected<DaemonConfig>()> reload_config;
};

/// Runs the daemon until *hooks.stop. The error: DDS could not start (nothing else is fatal: an IMU that fails is
/// retried and reported in the diagnostics).
[[nodiscard]] Status run(const DaemonConfig& cfg, const RunHooks& hooks);

}  // namespace imurt::daemon
