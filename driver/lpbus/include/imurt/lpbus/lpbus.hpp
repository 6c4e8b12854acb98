// LPBUS framing, commands and IMU data decoding (docs/protocol.md; facts in ../shared/docs/ig1-protocol.md).
// Pure code: no clock, no transport, no allocation in the parser or the decoders.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "imurt/types.hpp"

namespace imurt::lpbus {

inline constexpr std::uint8_t kStartByte = 0x3A;
inline constexpr std::size_t kHeaderSize = 7;   ///< start, id, command, length
inline constexpr std::size_t kTrailerSize = 4;  ///< LRC, CR, LF
inline constexpr std::size_t kMaxPayload = 256; ///< largest legal payload accepted (IMU data is <= 188 bytes)
inline constexpr std::size_t kMaxFrameSize = kHeaderSize + kMaxPayload + kTrailerSize;

/// Command (function) ids of the IG1 register set.
enum class Command : std::uint16_t {
  kAck = 0, kNack = 1,
  kWriteRegisters = 4, kRestoreFactoryValue = 5,
  kGotoCommandMode = 6, kGotoStreamMode = 7,
  kGetSensorStatus = 8, kGetImuData = 9,
  kGetSensorModel = 20, kGetFirmwareInfo = 21, kGetSerialNumber = 22, kGetFilterVersion = 23,
  kSetImuTransmitData = 30, kGetImuTransmitData = 31,
  kSetImuId = 32, kGetImuId = 33,
  kSetStreamFreq = 34, kGetStreamFreq = 35,
  kSetDegradOutput = 36, kGetDegradOutput = 37,
  kSetOrientationOffset = 38, kResetOrientationOffset = 39,
  kSetAccRange = 50, kGetAccRange = 51,
  kSetGyrRange = 60, kGetGyrRange = 61,
  kStartGyrCalibration = 62,
  kSetEnableGyrAutocalibration = 64, kGetEnableGyrAutocalibration = 65,
  kSetMagRange = 70, kGetMagRange = 71,
  kSetFilterMode = 90, kGetFilterMode = 91,
  kSetCanStartId = 110, kGetCanStartId = 111,
  kSetCanBaudrate = 112, kGetCanBaudrate = 113,
  kSetCanDataPrecision = 114, kGetCanDataPrecision = 115,
  kSetCanMode = 116, kGetCanMode = 117,
  kSetCanMapping = 118, kGetCanMapping = 119,
  kSetCanHeartbeat = 120, kGetCanHeartbeat = 121,
  kSetUartBaudrate = 130, kGetUartBaudrate = 131,
  kSetUartFormat = 132, kGetUartFormat = 133,
  kSetLpbusDataPrecision = 136, kGetLpbusDataPrecision = 137,
  kStartSync = 150, kStopSync = 151,
  kSetTimestamp = 152,
};

/// Name of a command id ("SET_STREAM_FREQ"), or nullptr when unknown.
const char* command_name(std::uint16_t command) noexcept;

/// One decoded frame. payload points into the parser's buffer and is valid until the next feed().
struct Frame {
  std::uint16_t sensor_id = 0;
  std::uint16_t command = 0;
  std::span<const std::uint8_t> payload;
  Nanoseconds host_time_ns = 0;  ///< receive time of the chunk that completed the frame
};

/// LRC: sum of bytes from the sensor id through the last payload byte, mod 65536.
std::uint16_t lrc(std::span<const std::uint8_t> id_to_payload_end) noexcept;

/// Checksum convention a host uses when writing to the sensor.
enum class HostChecksum { kStandard, kLegacy };  ///< kLegacy: firmware 3.0-3.1.2, (cmd + len as u16) + data bytes

/// Encodes one frame into out (must hold kHeaderSize + payload + kTrailerSize bytes). Returns bytes written, 0 if
/// out is too small or the payload exceeds kMaxPayload.
std::size_t encode(std::uint16_t sensor_id, std::uint16_t command, std::span<const std::uint8_t> payload,
                   std::span<std::uint8_t> out, HostChecksum checksum = HostChecksum::kStandard) noexcept;

/// Counters of the incremental parser.
struct ParserStats {
  std::uint64_t frames_ok = 0;
  std::uint64_t bad_checksum = 0;
  std::uint64_t bad_terminator = 0;
  std::uint64_t oversize_length = 0;
  std::uint64_t bytes_skipped = 0;  ///< bytes discarded while hunting for a start byte or after a bad frame
  std::uint64_t bytes_total = 0;
};

/// Incremental LPBUS parser: a pure state machine over bytes. Any chunking of the input yields the same frames.
/// After a bad frame it resumes at the next 0x3A after the bad start byte. Fixed buffer, no allocation.
class Parser {
 public:
  explicit Parser(std::size_t max_payload = kMaxPayload) noexcept;

  /// Feeds bytes; calls on_frame(const Frame&) for each good frame. host_time_ns is stamped on frames completed
  /// by this chunk.
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, Nanoseconds host_time_ns, OnFrame&& on_frame);

  [[nodiscard]] const ParserStats& stats() const noexcept { return stats_; }
  void reset() noexcept;  ///< drops any partial frame (counted as skipped)

 private:
  // Implementation detail; see lpbus.cpp / lpbus_parser.inl.
  std::array<std::uint8_t, kMaxFrameSize> buf_{};
  std::size_t len_ = 0;
  std::size_t max_payload_;
  ParserStats stats_{};
  friend struct ParserAccess;
};

// ---- Command payloads -------------------------------------------------------------------------------------------

/// Decoded command reply.
struct U32Reply { std::uint32_t value = 0; };
/// char[24], zero padded; returned without the padding.
std::string_view decode_string24(std::span<const std::uint8_t> payload) noexcept;
std::optional<std::uint32_t> decode_u32(std::span<const std::uint8_t> payload) noexcept;
std::optional<std::array<std::uint32_t, 16>> decode_can_mapping(std::span<const std::uint8_t> payload) noexcept;

// ---- IMU data (command 9) ---------------------------------------------------------------------------------------

/// Bits of the transmit mask (SET_IMU_TRANSMIT_DATA), in payload order.
enum OutputBit : std::uint32_t {
  kAccRaw = 0, kAccCalibrated = 1, kGyrIRaw = 2, kGyrIIRaw = 3, kGyrIBiasCalibrated = 4, kGyrIIBiasCalibrated = 5,
  kGyrIAlignCalibrated = 6, kGyrIIAlignCalibrated = 7, kMagRaw = 8, kMagCalibrated = 9, kAngularVelocity = 10,
  kQuaternion = 11, kEuler = 12, kLinearAcc = 13, kPressure = 14, kAltitude = 15, kTemperature = 16,
  kOutputCount = 17,
};

/// Number of components of an output (3, 4 for the quaternion, 1 for scalars).
constexpr int output_components(int bit) noexcept {
  return bit == kQuaternion ? 4 : (bit >= kPressure ? 1 : 3);
}

/// How to interpret the data payload: what the device was configured to send.
struct DataFormat {
  std::uint32_t mask = 0;            ///< transmit bitmask
  bool precision32 = true;           ///< true: float32; false: int16 fixed point
  bool radians = false;              ///< angle unit of gyro/euler outputs (SET_DEGRAD_OUTPUT)
  float gyr_i_rad_scale16 = 100.f;   ///< 16-bit scale of gyro I in radians mode (sources disagree: 100 or 1000)
};

/// Payload size for a format, bytes (timestamp included).
std::size_t data_payload_size(const DataFormat& fmt) noexcept;

/// One decoded data frame: every output in its wire unit (g, deg/s or rad/s, uT, ...) as floats, plus the raw int16
/// values in 16-bit mode. present has bit i set when output i was in the frame.
struct ImuData {
  std::uint32_t timestamp_ticks = 0;  ///< counts of 2 ms
  std::uint32_t present = 0;
  std::array<std::array<float, 4>, kOutputCount> value{};    ///< wire units
  std::array<std::array<std::int16_t, 4>, kOutputCount> raw16{};  ///< 16-bit mode only
};

/// Decodes a data payload. Returns false (and leaves out unspecified) when the payload size does not match fmt.
bool decode_data(std::span<const std::uint8_t> payload, const DataFormat& fmt, ImuData& out) noexcept;

/// Which gyroscope feeds the corrector.
enum class GyroSource { kAuto, kGyrI, kGyrII };  ///< kAuto: gyro I raw when present, else gyro II raw

/// Fills the SI part of an ImuSample from decoded data: acc raw (g -> m/s^2 via kStandardGravity), gyro raw
/// (deg/s or rad/s -> rad/s), sensor ticks, flags, and the 16-bit counts. Host time and sequence are left alone.
void to_sample(const ImuData& data, const DataFormat& fmt, GyroSource gyro, ImuSample& out) noexcept;

/// Encodes a data payload (the simulator's side). Values in wire units; in 16-bit mode they are scaled and rounded
/// with saturation. Returns bytes written, 0 if out is too small.
std::size_t encode_data(const ImuData& data, const DataFormat& fmt, std::span<std::uint8_t> out) noexcept;

/// 16-bit scale of an output (value = int16 / scale) for the given angle unit.
float scale16(int bit, const DataFormat& fmt) noexcept;

/// Sensor tick period.
inline constexpr Nanoseconds kTickNs = 2'000'000;

}  // namespace imurt::lpbus
