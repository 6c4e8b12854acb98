// LPBUS framing, commands and IMU data decoding (docs/protocol.md; facts in ../shared/docs/ig1-protocol.md).
// Pure code: no clock, no transport, no allocation, no exceptions in the parser, the encoders or the decoders.
// Thread context: none of it is shared; one Parser per byte stream, used by one thread.
// Frame::payload is valid only during the on_frame call (it may point into the INPUT chunk: zero-copy fast path).
// Accounting: ParserStats::bytes_total == bytes_in_frames + bytes_skipped + pending(). The Parser's second
// constructor argument is the checksum convention it validates.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string_view>

#include "imurt/core/counters.hpp"
#include "imurt/core/types.hpp"

namespace imurt::lpbus {

inline constexpr std::uint8_t kStartByte = 0x3A;
inline constexpr std::size_t kHeaderSize = 7;    ///< start, id, command, length
inline constexpr std::size_t kTrailerSize = 4;   ///< LRC, CR, LF
inline constexpr std::size_t kMaxPayload = 256;  ///< largest legal payload accepted (IMU data is <= 188 bytes)
inline constexpr std::size_t kMaxFrameSize = kHeaderSize + kMaxPayload + kTrailerSize;

/// Command (function) ids of the IG1 register set.
enum class Command : std::uint16_t {
  kAck = 0,
  kNack = 1,
  kWriteRegisters = 4,
  kRestoreFactoryValue = 5,
  kGotoCommandMode = 6,
  kGotoStreamMode = 7,
  kGetSensorStatus = 8,
  kGetImuData = 9,
  kGetSensorModel = 20,
  kGetFirmwareInfo = 21,
  kGetSerialNumber = 22,
  kGetFilterVersion = 23,
  kSetImuTransmitData = 30,
  kGetImuTransmitData = 31,
  kSetImuId = 32,
  kGetImuId = 33,
  kSetStreamFreq = 34,
  kGetStreamFreq = 35,
  kSetDegradOutput = 36,
  kGetDegradOutput = 37,
  kSetOrientationOffset = 38,
  kResetOrientationOffset = 39,
  kSetAccRange = 50,
  kGetAccRange = 51,
  kSetGyrRange = 60,
  kGetGyrRange = 61,
  kStartGyrCalibration = 62,
  kSetEnableGyrAutocalibration = 64,
  kGetEnableGyrAutocalibration = 65,
  kSetMagRange = 70,
  kGetMagRange = 71,
  kSetFilterMode = 90,
  kGetFilterMode = 91,
  kSetCanStartId = 110,
  kGetCanStartId = 111,
  kSetCanBaudrate = 112,
  kGetCanBaudrate = 113,
  kSetCanDataPrecision = 114,
  kGetCanDataPrecision = 115,
  kSetCanMode = 116,
  kGetCanMode = 117,
  kSetCanMapping = 118,
  kGetCanMapping = 119,
  kSetCanHeartbeat = 120,
  kGetCanHeartbeat = 121,
  kSetUartBaudrate = 130,
  kGetUartBaudrate = 131,
  kSetUartFormat = 132,
  kGetUartFormat = 133,
  kSetLpbusDataPrecision = 136,
  kGetLpbusDataPrecision = 137,
  kStartSync = 150,
  kStopSync = 151,
  kSetTimestamp = 152,
};

/// Name of a command id ("SET_STREAM_FREQ"), or nullptr when unknown.
const char* command_name(std::uint16_t command) noexcept;

/// What a frame of a command carries.
enum class PayloadKind : std::uint8_t {
  kNone,        ///< empty payload
  kU32,         ///< one u32, little-endian
  kString24,    ///< char[24], zero padded
  kCanMapping,  ///< 16 x u32
  kImuData,     ///< streamed data frame (section 3 of the protocol doc)
  kAckNack,     ///< the answer is an ACK or NACK frame (empty payload)
};

/// One row of the protocol doc's command table: what the host sends and what the sensor answers.
struct CommandInfo {
  Command command;
  const char* name;
  PayloadKind request;  ///< host -> sensor payload
  PayloadKind reply;    ///< sensor -> host: kAckNack for SETs and actions, else the GET's value
};

/// Every command of the table (ACK and NACK included, with request kNone / reply kNone), ascending ids.
std::span<const CommandInfo> command_table() noexcept;
/// Row of a command id, or nullptr when unknown.
const CommandInfo* command_info(std::uint16_t command) noexcept;

/// One decoded frame. payload is valid only during the on_frame call: it points either into the input chunk given
/// to feed() (zero-copy) or into the parser's buffer (frames that straddled chunks). Copy what you keep.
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

/// Legacy host checksum: command + length (as u16 words) + every payload byte, mod 65536. The sensor id is not part
/// of it (that is the difference from lrc() besides the word sums).
std::uint16_t legacy_checksum(std::uint16_t command, std::span<const std::uint8_t> payload) noexcept;

/// Encodes one frame into out (must hold kHeaderSize + payload + kTrailerSize bytes). Returns bytes written, 0 if
/// out is too small or the payload exceeds kMaxPayload.
std::size_t encode(std::uint16_t sensor_id, std::uint16_t command, std::span<const std::uint8_t> payload,
                   std::span<std::uint8_t> out, HostChecksum checksum = HostChecksum::kStandard) noexcept;

/// Frame size on the wire for a payload of n bytes.
constexpr std::size_t frame_size(std::size_t payload_size) noexcept {
  return kHeaderSize + payload_size + kTrailerSize;
}

/// Counters of the incremental parser (meanings: kParserCounters). Every byte fed is in exactly one of: a good frame
/// (bytes_in_frames), skipped (bytes_skipped), or still pending in the buffer (Parser::pending()).
struct ParserStats {
  std::uint64_t frames_ok = 0;
  std::uint64_t bad_checksum = 0;
  std::uint64_t bad_terminator = 0;
  std::uint64_t oversize_length = 0;
  std::uint64_t bytes_skipped = 0;
  std::uint64_t bytes_total = 0;
  std::uint64_t bytes_in_frames = 0;
};

/// The parser's counter set (imurt/core/counters.hpp), in the order the reports list it.
inline constexpr auto kParserCounters = std::to_array<Counter<ParserStats>>({
    {&ParserStats::frames_ok, "frames_ok", "frames", "good frames: length, CRLF and LRC all fine"},
    {&ParserStats::bad_checksum, "bad_checksum", "frames", "candidates whose header and CRLF were fine, LRC wrong"},
    {&ParserStats::bad_terminator, "bad_terminator", "frames",
     "candidates whose bytes at the CRLF position were not 0D 0A (checked before the LRC)"},
    {&ParserStats::oversize_length, "oversize_length", "frames", "candidates whose length field exceeded max_payload"},
    {&ParserStats::bytes_skipped, "bytes_skipped", "bytes",
     "bytes discarded while hunting for a start byte, and the start byte of every bad candidate"},
    {&ParserStats::bytes_total, "bytes_total", "bytes", "every byte fed"},
    {&ParserStats::bytes_in_frames, "bytes_in_frames", "bytes", "bytes of good frames, header to LF"},
});
constexpr const auto& counter_table(const ParserStats*) noexcept {
  return kParserCounters;
}

/// Incremental LPBUS parser: a pure state machine over bytes. Any chunking of the input yields the same frames.
/// A candidate frame starts at a 0x3A, is delimited by its length field, and is good iff length <= max_payload, the
/// two bytes after the LRC are 0D 0A and the LRC matches. After a bad candidate exactly one byte (its start byte) is
/// skipped and the hunt resumes at the next 0x3A after it. Fixed buffer, no allocation, no exceptions.
class Parser {
 public:
  /// max_payload is clamped to kMaxPayload. checksum: the convention frames are validated with (kStandard for
  /// everything a sensor sends; kLegacy only for a simulator of old firmware reading host frames).
  explicit Parser(std::size_t max_payload = kMaxPayload, HostChecksum checksum = HostChecksum::kStandard) noexcept;

  /// Feeds bytes; calls on_frame(const Frame&) for each good frame, in stream order. host_time_ns is stamped on
  /// frames completed by this chunk. on_frame must not call feed() on the same parser.
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, Nanoseconds host_time_ns, OnFrame&& on_frame);

  [[nodiscard]] const ParserStats& stats() const noexcept { return stats_; }
  /// Bytes of an incomplete candidate frame held in the buffer (always starts with 0x3A when non-zero).
  [[nodiscard]] std::size_t pending() const noexcept { return len_; }
  void reset() noexcept;        ///< drops any partial frame (counted as skipped)
  void reset_stats() noexcept;  ///< zeroes the counters; pending bytes are then not accounted (call after reset())

 private:
  enum class Check : std::uint8_t { kGood, kNeedMore, kOversize, kBadTerminator, kBadChecksum };
  // Validates a candidate starting at p[0] == 0x3A with n bytes available. On kGood, *size is the frame size.
  Check check(const std::uint8_t* p, std::size_t n, std::size_t* size) const noexcept;
  void count_bad(Check c) noexcept;
  template <typename OnFrame>
  void drain_buffer(Nanoseconds host_time_ns, OnFrame& on_frame);

  std::array<std::uint8_t, kMaxFrameSize> buf_{};
  std::size_t len_ = 0;
  std::size_t max_payload_;
  HostChecksum checksum_;
  ParserStats stats_{};
  friend struct ParserAccess;
};

// ---- Command payloads -------------------------------------------------------------------------------------------

/// Decoded command reply.
struct U32Reply {
  std::uint32_t value = 0;
};
/// char[24], zero padded; returned without the padding (up to the first NUL; all 24 bytes when there is none).
/// Returns an empty view when the payload is not 24 bytes. The view points into payload.
std::string_view decode_string24(std::span<const std::uint8_t> payload) noexcept;
/// A u32 payload (exactly 4 bytes, little-endian); nullopt otherwise.
std::optional<std::uint32_t> decode_u32(std::span<const std::uint8_t> payload) noexcept;
/// 16 x u32 (exactly 64 bytes); nullopt otherwise.
std::optional<std::array<std::uint32_t, 16>> decode_can_mapping(std::span<const std::uint8_t> payload) noexcept;

/// Largest frame any command encoder below writes (the data frame with every output in 32-bit mode).
inline constexpr std::size_t kMaxEncodedFrame = frame_size(188);

// Host side (requests). Each returns bytes written into out, 0 when out is too small. checksum: see HostChecksum.
/// A request without payload (GOTO_COMMAND_MODE, every GET, WRITE_REGISTERS, ...).
std::size_t encode_command(std::uint16_t sensor_id, Command command, std::span<std::uint8_t> out,
                           HostChecksum checksum = HostChecksum::kStandard) noexcept;
/// A request with one u32 (every SET but SET_CAN_MAPPING, SET_TIMESTAMP).
std::size_t encode_command_u32(std::uint16_t sensor_id, Command command, std::uint32_t value,
                               std::span<std::uint8_t> out, HostChecksum checksum = HostChecksum::kStandard) noexcept;
/// SET_CAN_MAPPING with its 16 channel codes.
std::size_t encode_command_can_mapping(std::uint16_t sensor_id, const std::array<std::uint32_t, 16>& mapping,
                                       std::span<std::uint8_t> out,
                                       HostChecksum checksum = HostChecksum::kStandard) noexcept;

// Device side (replies and data; always the standard LRC).
std::size_t encode_ack(std::uint16_t sensor_id, std::span<std::uint8_t> out) noexcept;
std::size_t encode_nack(std::uint16_t sensor_id, std::span<std::uint8_t> out) noexcept;
/// Reply to a GET carrying a u32 (the frame's command is the GET's id).
std::size_t encode_reply_u32(std::uint16_t sensor_id, Command command, std::uint32_t value,
                             std::span<std::uint8_t> out) noexcept;
/// Reply carrying char[24]: text truncated to 24 bytes, zero padded.
std::size_t encode_reply_string24(std::uint16_t sensor_id, Command command, std::string_view text,
                                  std::span<std::uint8_t> out) noexcept;
/// GET_CAN_MAPPING reply.
std::size_t encode_reply_can_mapping(std::uint16_t sensor_id, const std::array<std::uint32_t, 16>& mapping,
                                     std::span<std::uint8_t> out) noexcept;

// ---- IMU data (command 9) ---------------------------------------------------------------------------------------

/// Bits of the transmit mask (SET_IMU_TRANSMIT_DATA), in payload order.
enum OutputBit : std::uint32_t {
  kAccRaw = 0,
  kAccCalibrated = 1,
  kGyrIRaw = 2,
  kGyrIIRaw = 3,
  kGyrIBiasCalibrated = 4,
  kGyrIIBiasCalibrated = 5,
  kGyrIAlignCalibrated = 6,
  kGyrIIAlignCalibrated = 7,
  kMagRaw = 8,
  kMagCalibrated = 9,
  kAngularVelocity = 10,
  kQuaternion = 11,
  kEuler = 12,
  kLinearAcc = 13,
  kPressure = 14,
  kAltitude = 15,
  kTemperature = 16,
  kOutputCount = 17,
};

/// Mask bits that name an output (bits above 16 are ignored by the decoder and the size computation).
inline constexpr std::uint32_t kValidMask = (1u << kOutputCount) - 1u;

/// Number of components of an output (3, 4 for the quaternion, 1 for scalars).
constexpr int output_components(int bit) noexcept {
  return bit == static_cast<int>(kQuaternion) ? 4 : (bit >= static_cast<int>(kPressure) ? 1 : 3);
}

/// How to interpret the data payload: what the device was configured to send.
struct DataFormat {
  std::uint32_t mask = 0;           ///< transmit bitmask
  bool precision32 = true;          ///< true: float32; false: int16 fixed point
  bool radians = false;             ///< angle unit of gyro/euler outputs (SET_DEGRAD_OUTPUT)
  float gyr_i_rad_scale16 = 100.f;  ///< 16-bit scale of gyro I in radians mode (sources disagree: 100 or 1000)
};

/// Payload size for a format, bytes (timestamp included).
std::size_t data_payload_size(const DataFormat& fmt) noexcept;

/// One decoded data frame: every output in its wire unit (g, deg/s or rad/s, uT, ...) as floats, plus the raw int16
/// values in 16-bit mode. present has bit i set when output i was in the frame.
struct ImuData {
  std::uint32_t timestamp_ticks = 0;  ///< counts of 2 ms
  std::uint32_t present = 0;
  std::array<std::array<float, 4>, kOutputCount> value{};         ///< wire units
  std::array<std::array<std::int16_t, 4>, kOutputCount> raw16{};  ///< 16-bit mode only
};

/// Decodes a data payload. Returns false (and leaves out unspecified) when the payload size does not match fmt.
bool decode_data(std::span<const std::uint8_t> payload, const DataFormat& fmt, ImuData& out) noexcept;

/// Which gyroscope feeds the corrector.
enum class GyroSource { kAuto, kGyrI, kGyrII };  ///< kAuto: gyro I raw when present, else gyro II raw

/// Fills the SI part of an ImuSample from decoded data: acc raw (g -> m/s^2 via kStandardGravity), gyro raw
/// (deg/s or rad/s -> rad/s), sensor ticks, flags, and the 16-bit counts. Host time and sequence are left alone.
/// Flags: kFlagAcc, kFlagGyr, kFlagGyrII, kFlagRawCounts are set from the data; other flags are kept. An output
/// that is absent leaves its triad (and counts) zero.
void to_sample(const ImuData& data, const DataFormat& fmt, GyroSource gyro, ImuSample& out) noexcept;

/// The transmit-mask outputs that go into an AuxSample: quaternion, magnetometer (raw or calibrated), temperature.
inline constexpr std::uint32_t kAuxOutputs =
    (1u << kQuaternion) | (1u << kMagRaw) | (1u << kMagCalibrated) | (1u << kTemperature);

/// Fills an AuxSample's values and flags from decoded data: the quaternion (w, x, y, z) as it is, the magnetometer
/// uT -> T (the calibrated output when present, else the raw one; kAuxMagCalibrated says which), temperature degC.
/// Sequence and time are left alone. Returns the flags (0: the frame carries none of kAuxOutputs).
std::uint32_t to_aux(const ImuData& data, AuxSample& out) noexcept;

/// Encodes a data payload (the simulator's side) from the outputs in fmt.mask (data.present is not consulted).
/// Values in wire units; in 16-bit mode they are scaled, rounded to nearest and saturated to [-32768, 32767].
/// Returns bytes written, 0 if out is too small.
std::size_t encode_data(const ImuData& data, const DataFormat& fmt, std::span<std::uint8_t> out) noexcept;

/// A whole streamed data frame (command 9) around encode_data. Returns bytes written, 0 if out is too small.
std::size_t encode_data_frame(std::uint16_t sensor_id, const ImuData& data, const DataFormat& fmt,
                              std::span<std::uint8_t> out) noexcept;

/// 16-bit scale of an output (value = int16 / scale) for the given angle unit.
float scale16(int bit, const DataFormat& fmt) noexcept;

/// Sensor tick period.
inline constexpr Nanoseconds kTickNs = 2'000'000;

/// Unwraps the u32 sensor timestamp (counts of 2 ms, wraps after 99.4 days) into monotonic int64 ticks.
/// The step from the previous raw value is taken modulo 2^32 as a signed 32-bit difference d:
///  0 <= d <= max_forward_ticks           : normal step (across the wrap too); ticks += d
///  -reset_backward_ticks < d < 0         : out of order (should not happen on a sane link); ticks unchanged
///  otherwise (big backwards or forwards) : sensor reset or SET_TIMESTAMP; ticks += 1 (continuity unknown), reset set
///                                          (ResetStep::kLastStep: ticks += the last nonzero normal step instead)
/// Not thread-safe; one per stream. No allocation.
class TickUnwrapper {
 public:
  /// How far a reset advances the ticks. kOneTick: continuity unknown, the consumer re-anchors on the reset flag (the
  /// clock mapper). kLastStep: by the last nonzero normal step (1 before any), so the time step across the reset is
  /// the sample period, for recordings whose time steps feed an integration (calibration readers).
  enum class ResetStep { kOneTick, kLastStep };

  struct Result {
    std::int64_t ticks = 0;  ///< monotonic (non-decreasing) unwrapped ticks
    std::int64_t step = 0;   ///< ticks advanced by this update (0 on the first call and when out of order)
    bool first = false;      ///< first value seen (ticks == raw)
    bool reset = false;      ///< discontinuity: sensor reset / timestamp set
    bool out_of_order = false;
  };
  /// Defaults: a backwards jump of 1 s or more is a reset; a forward jump of more than 1 h is a reset too
  /// (e.g. a reset from a high count to 0 looks like a huge forward step modulo 2^32).
  explicit TickUnwrapper(std::uint32_t reset_backward_ticks = 500, std::uint32_t max_forward_ticks = 1'800'000,
                         ResetStep reset_step = ResetStep::kOneTick) noexcept
      : reset_backward_(reset_backward_ticks), max_forward_(max_forward_ticks), reset_step_(reset_step) {}

  Result update(std::uint32_t raw) noexcept;
  [[nodiscard]] std::uint64_t resets() const noexcept { return resets_; }
  [[nodiscard]] bool started() const noexcept { return started_; }
  void clear() noexcept {
    started_ = false;
    last_step_ = 1;
  }
  /// The stream was interrupted (a reconnect, a reconfigure): the device may have restarted meanwhile, so the next
  /// value is a reset when it is behind the last one by any amount (a counter that restarted after running less than
  /// reset_backward_ticks is not "out of order"). A value ahead is a normal step (the counter ran on).
  void interrupted() noexcept { interrupted_ = started_; }

 private:
  std::uint32_t reset_backward_;
  std::uint32_t max_forward_;
  ResetStep reset_step_;
  std::uint32_t last_raw_ = 0;
  std::int64_t ticks_ = 0;
  std::int64_t last_step_ = 1;  ///< last nonzero normal step (ResetStep::kLastStep)
  std::uint64_t resets_ = 0;
  bool started_ = false;
  bool interrupted_ = false;
};

}  // namespace imurt::lpbus

#include "imurt/lpbus/lpbus_parser.inl"
