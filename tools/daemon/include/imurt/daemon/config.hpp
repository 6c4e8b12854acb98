// imurtd's configuration (docs/daemon.md, "Configuration"): the IMUs, each with its own pipeline, topics and
// real-time settings, the DDS publication settings and the local socket. Read from a YAML file (every error names
// file:line:column and the key) or made from the one-IMU command line; validated whole before anything starts
// (each calibration file is loaded and checked for its corrector). Control-path code (allocates).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/ros2/dds.hpp"
#include "imurt/text/format.hpp"

namespace imurt::daemon {

/// The accepted range of each numeric key (and of imurtd's flags that set one): the file's errors name the key, its
/// line and column, the value and the range (docs/daemon.md, "Configuration").
inline constexpr text::NumberRange kRateHz{1, 1000, "a stream rate in Hz"};
inline constexpr text::NumberRange kRtPriority{0, 99, "a SCHED_FIFO priority (0: normal scheduling)"};
inline constexpr text::NumberRange kCpu{-1, 4095, "a CPU number (-1: none)"};
inline constexpr text::NumberRange kThreads{1, 2, "a thread count"};
inline constexpr text::NumberRange kReadPeriodMs{0, 100, "a read period in ms (0: every frame)"};
inline constexpr text::NumberRange kGyroNoise{1e-9, 1, "a white-noise density in rad/s/sqrt(Hz)"};
inline constexpr text::NumberRange kAccelNoise{1e-9, 10, "a white-noise density in m/s^2/sqrt(Hz)"};
inline constexpr text::NumberRange kMaxFileBytes{4096, 1099511627776.0, "a file size in bytes"};
inline constexpr text::NumberRange kMaxFileSeconds{1, 1e7, "seconds"};
inline constexpr text::NumberRange kMaxFiles{1, 100000, "a file count"};
inline constexpr text::NumberRange kDomainId{0, 232, "a DDS domain id"};
inline constexpr text::NumberRange kDepth{1, 100000, "a history depth"};

/// White-noise densities (Allan N) per axis x, y, z: the covariances' source when known.
struct NoiseDensity {
  std::array<double, 3> gyro{};   ///< rad/s/sqrt(Hz)
  std::array<double, 3> accel{};  ///< m/s^2/sqrt(Hz)
};

/// Rolling raw capture of one IMU (rolling_capture.hpp).
struct RecordingConfig {
  std::string directory;                     ///< existing directory; empty: no recording
  std::uint64_t max_file_bytes = 64u << 20;  ///< start a new file after this many bytes
  double max_file_seconds = 3600;            ///< ... or after this long
  std::uint32_t max_files = 24;              ///< keep this many files of this IMU (the oldest are deleted)
};

/// The sensor's own outputs to publish besides data_raw (`outputs:`, docs/daemon.md "Topics"). Each one asked for is
/// added to the device's transmit mask and read back at the handshake: a device that does not stream it fails the
/// start (never zeros instead).
struct ImuOutputs {
  bool quaternion = false;   ///< "quaternion": rt/<ns>/data (orientation + the corrected acc/gyro)
  bool mag = false;          ///< "mag": rt/<ns>/mag from the calibrated magnetometer output (LPBUS bit 9)
  bool mag_raw = false;      ///< "mag_raw": rt/<ns>/mag from the raw magnetometer output (LPBUS bit 8)
  bool temperature = false;  ///< "temperature": rt/<ns>/temperature
  [[nodiscard]] bool any() const noexcept { return quaternion || mag || mag_raw || temperature; }
};

/// Parses one output name into outs; the error says what is expected. The names: quaternion, mag, mag_raw,
/// temperature (mag and mag_raw exclude each other: both feed rt/<ns>/mag).
[[nodiscard]] Status add_output(const std::string& name, ImuOutputs& outs);

struct ImuConfig {
  std::string key;  ///< where it was configured ("imus[0]" in FILE, or "--port"), for messages
  std::string port;
  std::uint32_t baud = 921600;
  std::uint32_t rate_hz = 100;
  std::string calibration;  ///< calibration YAML; empty: identity
  std::string ros_namespace = "imu";
  std::string frame_id = "imu_link";
  int rt_priority = 80;  ///< SCHED_FIFO priority of the RT loop; 0: normal scheduling
  int cpu = -1;          ///< pin the driver and RT threads; -1: no pinning
  /// 1: the corrector runs on the driver thread, which then takes rt_priority (one wake-up per sample: about half
  /// the CPU, docs/realtime.md); 2: on its own RT thread behind the raw ring (`imurt stream`'s default).
  int threads = 1;
  /// 0: the driver wakes for every frame (lowest latency). 1..100: it reads every this many ms on average
  /// (SessionConfig::read_period_ns): fewer wake-ups, samples wait up to one period longer.
  std::uint32_t read_period_ms = 0;
  std::optional<NoiseDensity> noise;  ///< absent: from the live Allan estimate once determinable
  bool live_allan = true;             ///< accumulate Allan statistics on a background thread (diagnostics)
  RecordingConfig recording;          ///< directory empty: no recording
  ImuOutputs outputs;                 ///< default: data_raw only
};

struct DaemonConfig {
  std::string source;  ///< the file, or "command line"
  std::vector<ImuConfig> imus;
  ros2::DdsSettings dds;
  std::string socket_path = "/run/imurt/imurt.sock";  ///< empty: no local socket
};

/// Reads and validates a configuration file.
[[nodiscard]] Expected<DaemonConfig> load_config(const std::string& path);
/// Parses and validates configuration text; source names it in messages.
[[nodiscard]] Expected<DaemonConfig> parse_config(const std::string& text, const std::string& source);
/// Checks a configuration made elsewhere (the command line): ranges, names, unique namespaces, calibration files.
[[nodiscard]] Status validate(const DaemonConfig& cfg);

/// What SIGHUP can change in a running IMU without a restart (docs/daemon.md, "Signals"): its calibration file, its
/// noise densities (the covariances) and its frame id. Every other key of an IMU needs a restart.
/// The keys of `next` that differ from `running` and need a restart, as the file spells them ("rate", "port", ...).
[[nodiscard]] std::vector<std::string> keys_needing_restart(const ImuConfig& running, const ImuConfig& next);
/// The same for the daemon-wide settings ("publication", "socket").
[[nodiscard]] std::vector<std::string> keys_needing_restart(const DaemonConfig& running, const DaemonConfig& next);
/// Whether two noise settings are the same (both absent, or every density equal).
[[nodiscard]] bool same_noise(const std::optional<NoiseDensity>& a, const std::optional<NoiseDensity>& b) noexcept;

}  // namespace imurt::daemon
