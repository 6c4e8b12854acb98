// The simulated IG1: an LPBUS state machine. Bytes in -> bytes out, no I/O, no clock of its own: the caller feeds
// host bytes (receive) and one call per sensor sample (on_sample), and writes what comes out. docs/simulator.md
// lists every command, its validation and the choices made where the protocol doc is silent.
// Not thread-safe: one thread drives a Device.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"
#include "imurt/sim/config.hpp"
#include "imurt/sim/generator.hpp"

namespace imurt::sim {

/// The register set: what SET_* changes, WRITE_REGISTERS saves and RESTORE_FACTORY_VALUE restores.
struct DeviceSettings {
  std::uint16_t sensor_id = 1;
  std::uint32_t transmit_mask = 0;
  double stream_hz = 100;  ///< power-up value may be any rate (CLI --rate); SET_STREAM_FREQ takes the valid set only
  bool precision32 = true;
  bool radians = false;
  std::uint32_t acc_range_g = 16;
  std::uint32_t gyr_range_dps = 2000;
  std::uint32_t mag_range = 8;
  std::uint32_t filter_mode = 2;
  std::uint32_t gyr_autocalibration = 0;
  std::uint32_t orientation_offset = 0;
  std::uint32_t can_start_id = 0x514;
  std::uint32_t can_baud_kbps = 500;
  std::uint32_t can_precision = 0;
  std::uint32_t can_mode = 1;
  std::array<std::uint32_t, 16> can_mapping{};
  std::uint32_t can_heartbeat = 1;
  std::uint32_t uart_baud = 921600;
  std::uint32_t uart_format = 0;
};

/// Per-frame record of a data frame the device produced (what the driver should decode from it).
struct WireTruth {
  std::uint64_t frame = 0;  ///< data frames produced since start (all power cycles)
  std::uint32_t ticks = 0;  ///< sensor timestamp in the frame
  ImuSample sample{};       ///< lpbus::to_sample of the encoded payload (acc raw, gyro raw per GyroSource::kAuto)
  AuxSample aux{};          ///< lpbus::to_aux of the encoded payload (flags 0: no quaternion, mag, temperature)
  bool has_acc = false, has_gyr = false;
};

struct DeviceCounters {
  std::uint64_t commands = 0;  ///< frames addressed to us
  std::uint64_t acks = 0, nacks = 0, get_replies = 0;
  std::uint64_t other_id = 0;  ///< frames addressed to another sensor id (ignored)
  std::uint64_t data_frames = 0;
  std::uint64_t power_cycles = 0;
};

class Device {
 public:
  explicit Device(const SimConfig& cfg);

  /// Host -> sensor bytes; reply frames are appended to out in order.
  void receive(std::span<const std::uint8_t> bytes, std::vector<std::uint8_t>& out);

  /// One sensor sample at sensor time truth.t (called at every sample period, also in command mode, so the
  /// physics and the timestamp counter keep running). In stream mode writes a data frame into out (at least
  /// lpbus::kMaxEncodedFrame bytes) and returns its size, else 0. wt (optional) receives the frame's truth.
  std::size_t on_sample(const TrueSample& truth, const RawSample& raw, std::span<std::uint8_t> out,
                        WireTruth* wt = nullptr);

  /// Power off and on at sensor time t: saved (WRITE_REGISTERS) settings, timestamp counter back to start_ticks
  /// (counting from t), mode per config.
  void power_cycle(double t);
  /// Another unit of the same model from now on: GET_SERIAL_NUMBER answers serial (a fault: FaultConfig).
  void set_serial(const std::string& serial) { cfg_.device.serial = serial; }

  [[nodiscard]] bool streaming() const noexcept { return streaming_; }
  [[nodiscard]] double stream_hz() const noexcept { return settings_.stream_hz; }
  [[nodiscard]] const DeviceSettings& settings() const noexcept { return settings_; }
  [[nodiscard]] const DeviceCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const lpbus::ParserStats& parser_stats() const noexcept { return parser_.stats(); }
  [[nodiscard]] lpbus::DataFormat format() const noexcept;
  /// Every output of the transmit mask for the latest sample, in wire units (float, before any 16-bit rounding),
  /// filled in stream and command mode alike: the CAN output's source (can_runner.hpp), one model for both links.
  [[nodiscard]] const lpbus::ImuData& last_data() const noexcept { return data_; }
  /// Timestamp the next sample at sensor time t would carry.
  [[nodiscard]] std::uint32_t ticks_at(double t) const noexcept;
  /// u32 of GET_SENSOR_STATUS: bit 0 command mode, bit 1 gyro calibration running.
  [[nodiscard]] std::uint32_t status() const noexcept;

 private:
  void handle(const lpbus::Frame& f, std::vector<std::uint8_t>& out);
  void fill_data(const TrueSample& truth, const RawSample& raw);
  void emit(std::vector<std::uint8_t>& out, std::size_t n);

  SimConfig cfg_;
  DeviceSettings factory_, saved_, settings_;
  lpbus::Parser parser_;
  bool streaming_ = true;
  std::uint32_t tick_base_ = 0;
  double tick_t0_ = 0;  // sensor time at which the counter read tick_base_
  double now_ = 0;      // sensor time of the latest sample
  bool have_sample_ = false;
  lpbus::ImuData data_{};
  // START_GYR_CALIBRATION: average gyro I over a window, then subtract it in the bias-calibrated outputs.
  Eigen::Vector3d gyr_bias_est_ = Eigen::Vector3d::Zero(), gyr_cal_sum_ = Eigen::Vector3d::Zero();
  double gyr_cal_until_ = -1;
  std::uint64_t gyr_cal_n_ = 0;
  Eigen::Matrix3d acc_tk_, gyr_tk_;  // on-board "calibrated" outputs use the true T K, b (factory calibration)
  DeviceCounters counters_;
  std::uint64_t frames_ = 0;
  std::array<std::uint8_t, lpbus::kMaxEncodedFrame> tmp_{};
};

/// Settings at power-up from the configuration.
DeviceSettings settings_from_config(const SimConfig& cfg);

}  // namespace imurt::sim
