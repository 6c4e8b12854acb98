// LPBUS codec: command table, checksums, frame and payload encoders, data decoding, tick unwrapping.
#include "imurt/lpbus/lpbus.hpp"

#include <bit>
#include <cmath>
#include <limits>

namespace imurt::lpbus {

namespace {

using PK = PayloadKind;

// The protocol doc's table (section 2). Requests: GETs and actions carry nothing; SETs carry their value.
// Replies: a GET answers with its value under its own id; SETs and actions answer ACK or NACK.
constexpr CommandInfo kTable[] = {
    {Command::kAck, "ACK", PK::kNone, PK::kNone},
    {Command::kNack, "NACK", PK::kNone, PK::kNone},
    {Command::kWriteRegisters, "WRITE_REGISTERS", PK::kNone, PK::kAckNack},
    {Command::kRestoreFactoryValue, "RESTORE_FACTORY_VALUE", PK::kNone, PK::kAckNack},
    {Command::kGotoCommandMode, "GOTO_COMMAND_MODE", PK::kNone, PK::kAckNack},
    {Command::kGotoStreamMode, "GOTO_STREAM_MODE", PK::kNone, PK::kAckNack},
    {Command::kGetSensorStatus, "GET_SENSOR_STATUS", PK::kNone, PK::kU32},
    {Command::kGetImuData, "GET_IMU_DATA", PK::kNone, PK::kImuData},
    {Command::kGetSensorModel, "GET_SENSOR_MODEL", PK::kNone, PK::kString24},
    {Command::kGetFirmwareInfo, "GET_FIRMWARE_INFO", PK::kNone, PK::kString24},
    {Command::kGetSerialNumber, "GET_SERIAL_NUMBER", PK::kNone, PK::kString24},
    {Command::kGetFilterVersion, "GET_FILTER_VERSION", PK::kNone, PK::kString24},
    {Command::kSetImuTransmitData, "SET_IMU_TRANSMIT_DATA", PK::kU32, PK::kAckNack},
    {Command::kGetImuTransmitData, "GET_IMU_TRANSMIT_DATA", PK::kNone, PK::kU32},
    {Command::kSetImuId, "SET_IMU_ID", PK::kU32, PK::kAckNack},
    {Command::kGetImuId, "GET_IMU_ID", PK::kNone, PK::kU32},
    {Command::kSetStreamFreq, "SET_STREAM_FREQ", PK::kU32, PK::kAckNack},
    {Command::kGetStreamFreq, "GET_STREAM_FREQ", PK::kNone, PK::kU32},
    {Command::kSetDegradOutput, "SET_DEGRAD_OUTPUT", PK::kU32, PK::kAckNack},
    {Command::kGetDegradOutput, "GET_DEGRAD_OUTPUT", PK::kNone, PK::kU32},
    {Command::kSetOrientationOffset, "SET_ORIENTATION_OFFSET", PK::kU32, PK::kAckNack},
    {Command::kResetOrientationOffset, "RESET_ORIENTATION_OFFSET", PK::kNone, PK::kAckNack},
    {Command::kSetAccRange, "SET_ACC_RANGE", PK::kU32, PK::kAckNack},
    {Command::kGetAccRange, "GET_ACC_RANGE", PK::kNone, PK::kU32},
    {Command::kSetGyrRange, "SET_GYR_RANGE", PK::kU32, PK::kAckNack},
    {Command::kGetGyrRange, "GET_GYR_RANGE", PK::kNone, PK::kU32},
    {Command::kStartGyrCalibration, "START_GYR_CALIBRATION", PK::kNone, PK::kAckNack},
    {Command::kSetEnableGyrAutocalibration, "SET_ENABLE_GYR_AUTOCALIBRATION", PK::kU32, PK::kAckNack},
    {Command::kGetEnableGyrAutocalibration, "GET_ENABLE_GYR_AUTOCALIBRATION", PK::kNone, PK::kU32},
    {Command::kSetMagRange, "SET_MAG_RANGE", PK::kU32, PK::kAckNack},
    {Command::kGetMagRange, "GET_MAG_RANGE", PK::kNone, PK::kU32},
    {Command::kSetFilterMode, "SET_FILTER_MODE", PK::kU32, PK::kAckNack},
    {Command::kGetFilterMode, "GET_FILTER_MODE", PK::kNone, PK::kU32},
    {Command::kSetCanStartId, "SET_CAN_START_ID", PK::kU32, PK::kAckNack},
    {Command::kGetCanStartId, "GET_CAN_START_ID", PK::kNone, PK::kU32},
    {Command::kSetCanBaudrate, "SET_CAN_BAUDRATE", PK::kU32, PK::kAckNack},
    {Command::kGetCanBaudrate, "GET_CAN_BAUDRATE", PK::kNone, PK::kU32},
    {Command::kSetCanDataPrecision, "SET_CAN_DATA_PRECISION", PK::kU32, PK::kAckNack},
    {Command::kGetCanDataPrecision, "GET_CAN_DATA_PRECISION", PK::kNone, PK::kU32},
    {Command::kSetCanMode, "SET_CAN_MODE", PK::kU32, PK::kAckNack},
    {Command::kGetCanMode, "GET_CAN_MODE", PK::kNone, PK::kU32},
    {Command::kSetCanMapping, "SET_CAN_MAPPING", PK::kCanMapping, PK::kAckNack},
    {Command::kGetCanMapping, "GET_CAN_MAPPING", PK::kNone, PK::kCanMapping},
    {Command::kSetCanHeartbeat, "SET_CAN_HEARTBEAT", PK::kU32, PK::kAckNack},
    {Command::kGetCanHeartbeat, "GET_CAN_HEARTBEAT", PK::kNone, PK::kU32},
    {Command::kSetUartBaudrate, "SET_UART_BAUDRATE", PK::kU32, PK::kAckNack},
    {Command::kGetUartBaudrate, "GET_UART_BAUDRATE", PK::kNone, PK::kU32},
    {Command::kSetUartFormat, "SET_UART_FORMAT", PK::kU32, PK::kAckNack},
    {Command::kGetUartFormat, "GET_UART_FORMAT", PK::kNone, PK::kU32},
    {Command::kSetLpbusDataPrecision, "SET_LPBUS_DATA_PRECISION", PK::kU32, PK::kAckNack},
    {Command::kGetLpbusDataPrecision, "GET_LPBUS_DATA_PRECISION", PK::kNone, PK::kU32},
    {Command::kStartSync, "START_SYNC", PK::kNone, PK::kAckNack},
    {Command::kStopSync, "STOP_SYNC", PK::kNone, PK::kAckNack},
    {Command::kSetTimestamp, "SET_TIMESTAMP", PK::kU32, PK::kAckNack},
};

inline void store_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void store_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
inline std::uint32_t load_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

std::size_t encode_u32_frame(std::uint16_t id, std::uint16_t cmd, std::uint32_t value, std::span<std::uint8_t> out,
                             HostChecksum checksum) noexcept {
  std::array<std::uint8_t, 4> payload{};
  store_u32(payload.data(), value);
  return encode(id, cmd, payload, out, checksum);
}

std::size_t encode_mapping_frame(std::uint16_t id, std::uint16_t cmd, const std::array<std::uint32_t, 16>& mapping,
                                 std::span<std::uint8_t> out, HostChecksum checksum) noexcept {
  std::array<std::uint8_t, 64> payload{};
  for (std::size_t i = 0; i < mapping.size(); ++i) store_u32(payload.data() + 4 * i, mapping[i]);
  return encode(id, cmd, payload, out, checksum);
}

constexpr std::uint16_t id_of(Command c) noexcept {
  return static_cast<std::uint16_t>(c);
}

}  // namespace

// ---- Commands ---------------------------------------------------------------------------------------------------

std::span<const CommandInfo> command_table() noexcept {
  return kTable;
}

const CommandInfo* command_info(std::uint16_t command) noexcept {
  for (const CommandInfo& row : kTable) {
    if (id_of(row.command) == command) return &row;
  }
  return nullptr;
}

const char* command_name(std::uint16_t command) noexcept {
  const CommandInfo* row = command_info(command);
  return row != nullptr ? row->name : nullptr;
}

// ---- Framing ----------------------------------------------------------------------------------------------------

std::uint16_t lrc(std::span<const std::uint8_t> id_to_payload_end) noexcept {
  // The u32 sum wraps mod 2^32; its low 16 bits are the sum mod 2^16 all the same.
  return static_cast<std::uint16_t>(detail::sum_bytes(id_to_payload_end.data(), id_to_payload_end.size()));
}

std::uint16_t legacy_checksum(std::uint16_t command, std::span<const std::uint8_t> payload) noexcept {
  std::uint32_t s = static_cast<std::uint32_t>(command) + static_cast<std::uint32_t>(payload.size());
  for (std::uint8_t b : payload) s += b;
  return static_cast<std::uint16_t>(s);
}

std::size_t encode(std::uint16_t sensor_id, std::uint16_t command, std::span<const std::uint8_t> payload,
                   std::span<std::uint8_t> out, HostChecksum checksum) noexcept {
  if (payload.size() > kMaxPayload) return 0;
  const std::size_t total = frame_size(payload.size());
  if (out.size() < total) return 0;
  std::uint8_t* p = out.data();
  p[0] = kStartByte;
  store_u16(p + 1, sensor_id);
  store_u16(p + 3, command);
  store_u16(p + 5, static_cast<std::uint16_t>(payload.size()));
  if (!payload.empty()) std::memcpy(p + kHeaderSize, payload.data(), payload.size());
  const std::uint16_t sum = checksum == HostChecksum::kStandard
                                ? lrc(std::span<const std::uint8_t>(p + 1, 6 + payload.size()))
                                : legacy_checksum(command, payload);
  store_u16(p + kHeaderSize + payload.size(), sum);
  p[kHeaderSize + payload.size() + 2] = 0x0D;
  p[kHeaderSize + payload.size() + 3] = 0x0A;
  return total;
}

Parser::Parser(std::size_t max_payload, HostChecksum checksum) noexcept
    : max_payload_(std::min(max_payload, kMaxPayload)), checksum_(checksum) {}

void Parser::reset() noexcept {
  stats_.bytes_skipped += len_;
  len_ = 0;
}

void Parser::reset_stats() noexcept {
  stats_ = ParserStats{};
}

// ---- Command payloads -------------------------------------------------------------------------------------------

std::string_view decode_string24(std::span<const std::uint8_t> payload) noexcept {
  if (payload.size() != 24) return {};
  const auto* chars = reinterpret_cast<const char*>(payload.data());
  std::size_t n = 0;
  while (n < 24 && chars[n] != '\0') ++n;
  return {chars, n};
}

std::optional<std::uint32_t> decode_u32(std::span<const std::uint8_t> payload) noexcept {
  if (payload.size() != 4) return std::nullopt;
  return load_u32(payload.data());
}

std::optional<std::array<std::uint32_t, 16>> decode_can_mapping(std::span<const std::uint8_t> payload) noexcept {
  if (payload.size() != 64) return std::nullopt;
  std::array<std::uint32_t, 16> m{};
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = load_u32(payload.data() + 4 * i);
  return m;
}

std::size_t encode_command(std::uint16_t sensor_id, Command command, std::span<std::uint8_t> out,
                           HostChecksum checksum) noexcept {
  return encode(sensor_id, id_of(command), {}, out, checksum);
}

std::size_t encode_command_u32(std::uint16_t sensor_id, Command command, std::uint32_t value,
                               std::span<std::uint8_t> out, HostChecksum checksum) noexcept {
  return encode_u32_frame(sensor_id, id_of(command), value, out, checksum);
}

std::size_t encode_command_can_mapping(std::uint16_t sensor_id, const std::array<std::uint32_t, 16>& mapping,
                                       std::span<std::uint8_t> out, HostChecksum checksum) noexcept {
  return encode_mapping_frame(sensor_id, id_of(Command::kSetCanMapping), mapping, out, checksum);
}

std::size_t encode_ack(std::uint16_t sensor_id, std::span<std::uint8_t> out) noexcept {
  return encode(sensor_id, id_of(Command::kAck), {}, out);
}

std::size_t encode_nack(std::uint16_t sensor_id, std::span<std::uint8_t> out) noexcept {
  return encode(sensor_id, id_of(Command::kNack), {}, out);
}

std::size_t encode_reply_u32(std::uint16_t sensor_id, Command command, std::uint32_t value,
                             std::span<std::uint8_t> out) noexcept {
  return encode_u32_frame(sensor_id, id_of(command), value, out, HostChecksum::kStandard);
}

std::size_t encode_reply_string24(std::uint16_t sensor_id, Command command, std::string_view text,
                                  std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, 24> payload{};
  if (!text.empty()) std::memcpy(payload.data(), text.data(), std::min<std::size_t>(text.size(), payload.size()));
  return encode(sensor_id, id_of(command), payload, out);
}

std::size_t encode_reply_can_mapping(std::uint16_t sensor_id, const std::array<std::uint32_t, 16>& mapping,
                                     std::span<std::uint8_t> out) noexcept {
  return encode_mapping_frame(sensor_id, id_of(Command::kGetCanMapping), mapping, out, HostChecksum::kStandard);
}

// ---- IMU data ---------------------------------------------------------------------------------------------------

float scale16(int bit, const DataFormat& fmt) noexcept {
  switch (bit) {
    case kAccRaw:
    case kAccCalibrated:
    case kLinearAcc:
      return 1000.f;
    case kGyrIRaw:
    case kGyrIBiasCalibrated:
    case kGyrIAlignCalibrated:
      return fmt.radians ? fmt.gyr_i_rad_scale16 : 10.f;
    case kGyrIIRaw:
    case kGyrIIBiasCalibrated:
    case kGyrIIAlignCalibrated:
      return fmt.radians ? 100.f : 10.f;
    case kMagRaw:
    case kMagCalibrated:
    case kAngularVelocity:
      return 100.f;
    case kQuaternion:
      return 10000.f;
    case kEuler:
      return fmt.radians ? 10000.f : 100.f;
    case kPressure:
      return 100.f;
    case kAltitude:
      return 10.f;
    case kTemperature:
      return 100.f;
    default:
      return 1.f;
  }
}

std::size_t data_payload_size(const DataFormat& fmt) noexcept {
  // Bits 0-13 but the quaternion (11) carry 3 components, the quaternion 4, bits 14-16 one each.
  const std::size_t components = 3 * static_cast<std::size_t>(std::popcount(fmt.mask & 0x37FFu)) +
                                 4 * static_cast<std::size_t>((fmt.mask >> kQuaternion) & 1u) +
                                 static_cast<std::size_t>(std::popcount(fmt.mask & 0x1C000u));
  return 4 + components * (fmt.precision32 ? 4 : 2);
}

bool decode_data(std::span<const std::uint8_t> payload, const DataFormat& fmt, ImuData& out) noexcept {
  if (payload.size() != data_payload_size(fmt)) return false;
  const std::uint8_t* p = payload.data();
  out.timestamp_ticks = load_u32(p);
  p += 4;
  out.present = fmt.mask & kValidMask;
  out.value = {};
  out.raw16 = {};
  // Only the bits that are set, in ascending order (the payload order).
  for (std::uint32_t m = out.present; m != 0; m &= m - 1) {
    const int bit = std::countr_zero(m);
    auto& v = out.value[static_cast<std::size_t>(bit)];
    const int n = output_components(bit);
    if (fmt.precision32) {
      for (int c = 0; c < n; ++c, p += 4) v[static_cast<std::size_t>(c)] = std::bit_cast<float>(load_u32(p));
    } else {
      auto& r = out.raw16[static_cast<std::size_t>(bit)];
      const float scale = scale16(bit, fmt);
      for (int c = 0; c < n; ++c, p += 2) {
        const auto raw = static_cast<std::int16_t>(detail::load_u16(p));
        r[static_cast<std::size_t>(c)] = raw;
        v[static_cast<std::size_t>(c)] = static_cast<float>(raw) / scale;  // exactly int16 / scale, as documented
      }
    }
  }
  return true;
}

std::size_t encode_data(const ImuData& data, const DataFormat& fmt, std::span<std::uint8_t> out) noexcept {
  const std::size_t size = data_payload_size(fmt);
  if (out.size() < size) return 0;
  std::uint8_t* p = out.data();
  store_u32(p, data.timestamp_ticks);
  p += 4;
  for (int bit = 0; bit < static_cast<int>(kOutputCount); ++bit) {
    if (((fmt.mask >> bit) & 1u) == 0) continue;
    const auto& v = data.value[static_cast<std::size_t>(bit)];
    const int n = output_components(bit);
    if (fmt.precision32) {
      for (int c = 0; c < n; ++c, p += 4) store_u32(p, std::bit_cast<std::uint32_t>(v[static_cast<std::size_t>(c)]));
    } else {
      const double scale = scale16(bit, fmt);
      for (int c = 0; c < n; ++c, p += 2) {
        double x = std::nearbyint(static_cast<double>(v[static_cast<std::size_t>(c)]) * scale);
        if (!(x >= -32768.0)) x = std::isnan(x) ? 0.0 : -32768.0;  // NaN has no int16: send 0
        if (x > 32767.0) x = 32767.0;
        const auto raw = static_cast<std::int16_t>(x);
        store_u16(p, static_cast<std::uint16_t>(raw));
      }
    }
  }
  return size;
}

std::size_t encode_data_frame(std::uint16_t sensor_id, const ImuData& data, const DataFormat& fmt,
                              std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, kMaxPayload> payload{};
  const std::size_t n = encode_data(data, fmt, payload);
  if (n == 0) return 0;
  return encode(sensor_id, id_of(Command::kGetImuData), std::span<const std::uint8_t>(payload.data(), n), out);
}

void to_sample(const ImuData& data, const DataFormat& fmt, GyroSource gyro, ImuSample& out) noexcept {
  constexpr std::uint32_t kCodecFlags = kFlagAcc | kFlagGyr | kFlagGyrII | kFlagRawCounts;
  std::uint32_t flags = out.flags & ~kCodecFlags;
  out.sensor_ticks = data.timestamp_ticks;
  out.acc = {};
  out.gyr = {};
  out.acc_counts = {};
  out.gyr_counts = {};
  const bool counts = !fmt.precision32;
  if (counts) flags |= kFlagRawCounts;

  if ((data.present >> kAccRaw) & 1u) {
    flags |= kFlagAcc;
    for (std::size_t i = 0; i < 3; ++i) {
      out.acc[i] = static_cast<float>(static_cast<double>(data.value[kAccRaw][i]) * kStandardGravity);
      if (counts) out.acc_counts[i] = data.raw16[kAccRaw][i];
    }
  }

  const bool have_i = (data.present >> kGyrIRaw) & 1u;
  const bool have_ii = (data.present >> kGyrIIRaw) & 1u;
  constexpr int kI = kGyrIRaw;
  constexpr int kII = kGyrIIRaw;
  int bit = -1;
  switch (gyro) {
    case GyroSource::kAuto:
      bit = have_i ? kI : (have_ii ? kII : -1);
      break;
    case GyroSource::kGyrI:
      bit = have_i ? kI : -1;
      break;
    case GyroSource::kGyrII:
      bit = have_ii ? kII : -1;
      break;
  }
  if (bit >= 0) {
    const auto b = static_cast<std::size_t>(bit);
    flags |= kFlagGyr;
    if (bit == kII) flags |= kFlagGyrII;
    const double to_rad = fmt.radians ? 1.0 : kDegToRad;
    for (std::size_t i = 0; i < 3; ++i) {
      out.gyr[i] = static_cast<float>(static_cast<double>(data.value[b][i]) * to_rad);
      if (counts) out.gyr_counts[i] = data.raw16[b][i];
    }
  }
  out.flags = flags;
}

std::uint32_t to_aux(const ImuData& data, AuxSample& out) noexcept {
  std::uint32_t flags = 0;
  const auto has = [&data](std::uint32_t bit) { return ((data.present >> bit) & 1u) != 0; };
  if (has(kQuaternion)) {
    flags |= kAuxQuaternion;
    for (std::size_t i = 0; i < 4; ++i) out.quaternion[i] = data.value[kQuaternion][i];
  }
  const bool cal = has(kMagCalibrated);
  if (cal || has(kMagRaw)) {
    flags |= kAuxMag | (cal ? kAuxMagCalibrated : 0u);
    const auto& uT = data.value[cal ? kMagCalibrated : kMagRaw];
    for (std::size_t i = 0; i < 3; ++i) out.mag[i] = static_cast<float>(static_cast<double>(uT[i]) * 1e-6);
  }
  if (has(kTemperature)) {
    flags |= kAuxTemperature;
    out.temperature_c = data.value[kTemperature][0];
  }
  out.flags = flags;
  return flags;
}

// ---- Ticks ------------------------------------------------------------------------------------------------------

TickUnwrapper::Result TickUnwrapper::update(std::uint32_t raw) noexcept {
  Result r;
  if (!started_) {
    started_ = true;
    last_raw_ = raw;
    ticks_ = raw;
    r.ticks = ticks_;
    r.first = true;
    return r;
  }
  // Signed modulo-2^32 difference: a wrap from 0xFFFFFFFF to 0 is a step of +1.
  const auto d = static_cast<std::int32_t>(raw - last_raw_);
  const bool interrupted = interrupted_;
  interrupted_ = false;
  if (d >= 0 && static_cast<std::uint32_t>(d) <= max_forward_) {
    ticks_ += d;
    r.step = d;
    if (d > 0) last_step_ = d;
    last_raw_ = raw;
  } else if (d < 0 && !interrupted && static_cast<std::uint32_t>(-static_cast<std::int64_t>(d)) < reset_backward_) {
    r.out_of_order = true;  // keep last_raw_: the stream continues from the newest value seen
  } else {
    r.step = reset_step_ == ResetStep::kLastStep ? last_step_ : 1;
    ticks_ += r.step;
    r.reset = true;
    ++resets_;
    last_raw_ = raw;
  }
  r.ticks = ticks_;
  return r;
}

}  // namespace imurt::lpbus
