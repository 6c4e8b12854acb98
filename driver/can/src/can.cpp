// The IG1-CAN decoder and encoder (can.hpp).
#include "imurt/can/can.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

namespace imurt::can {

namespace {

constexpr Nanoseconds kMaxGapNs = 3600LL * 1'000'000'000;  // receive-time step beyond which a log is another recording

using lpbus::OutputBit;

// Codes 1..45 in table order: the output and its number of components (protocol doc section 5).
struct Range {
  int first_code;
  int output;
};
constexpr std::array<Range, 16> kRanges = {{
    {1, lpbus::kAccRaw},
    {4, lpbus::kAccCalibrated},
    {7, lpbus::kGyrIRaw},
    {10, lpbus::kGyrIIRaw},
    {13, lpbus::kGyrIBiasCalibrated},
    {16, lpbus::kGyrIIBiasCalibrated},
    {19, lpbus::kGyrIAlignCalibrated},
    {22, lpbus::kGyrIIAlignCalibrated},
    {25, lpbus::kMagRaw},
    {28, lpbus::kMagCalibrated},
    {31, lpbus::kAngularVelocity},
    {34, lpbus::kQuaternion},
    {38, lpbus::kEuler},
    {41, lpbus::kLinearAcc},
    {44, lpbus::kPressure},
    {45, lpbus::kTemperature},
}};

constexpr std::array<std::string_view, lpbus::kOutputCount> kKeys = {
    "acc_raw",     "acc_calibrated", "gyro_i_raw",       "gyro_ii_raw",
    "gyro_i_bias", "gyro_ii_bias",   "gyro_i_align",     "gyro_ii_align",
    "mag_raw",     "mag_calibrated", "angular_velocity", "quaternion",
    "euler",       "linear_acc",     "pressure",         "",
    "temperature"};

constexpr std::array<std::string_view, lpbus::kOutputCount> kNames = {"acc raw",
                                                                      "acc calibrated",
                                                                      "gyro I raw",
                                                                      "gyro II raw",
                                                                      "gyro I bias-calibrated",
                                                                      "gyro II bias-calibrated",
                                                                      "gyro I alignment-calibrated",
                                                                      "gyro II alignment-calibrated",
                                                                      "mag raw",
                                                                      "mag calibrated",
                                                                      "angular velocity",
                                                                      "quaternion",
                                                                      "Euler angles",
                                                                      "linear acceleration",
                                                                      "pressure",
                                                                      "altitude",
                                                                      "temperature"};

bool is_gyro_ii(int output) noexcept {
  return output == lpbus::kGyrIIRaw || output == lpbus::kGyrIIBiasCalibrated || output == lpbus::kGyrIIAlignCalibrated;
}

std::string cfg_text(const char* what, unsigned long long v) {
  return std::string(what) + " " + std::to_string(v);
}

void store_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
std::uint16_t load_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
void store_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t load_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// Byte offset of channel c in its frame, and the frame: 16-bit 4 channels per frame, 32-bit 2.
struct Slot {
  int frame;
  int offset;
};
constexpr Slot slot(int channel, Precision p) noexcept {
  return p == Precision::k16 ? Slot{channel / 4, 2 * (channel % 4)} : Slot{channel / 2, 4 * (channel % 2)};
}
constexpr int channels_on_wire(Precision p) noexcept {
  return p == Precision::k16 ? kChannels : kFloatChannels;
}

}  // namespace

CodeInfo code_info(std::uint32_t code) noexcept {
  if (code == 0 || code > static_cast<std::uint32_t>(kMaxCode)) return {};
  int k = static_cast<int>(kRanges.size()) - 1;
  while (static_cast<std::uint32_t>(kRanges[static_cast<std::size_t>(k)].first_code) > code) --k;
  const Range& r = kRanges[static_cast<std::size_t>(k)];
  return {r.output, static_cast<int>(code) - r.first_code};
}

std::string code_name(std::uint32_t code) {
  if (code == 0) return "unused";
  const CodeInfo ci = code_info(code);
  if (ci.output < 0) return "invalid";
  std::string n(kNames[static_cast<std::size_t>(ci.output)]);
  const int comps = lpbus::output_components(ci.output);
  if (comps == 1) return n;
  static constexpr std::string_view kXyz = "xyz", kWxyz = "wxyz";
  return n + " " + (comps == 4 ? kWxyz : kXyz)[static_cast<std::size_t>(ci.component)];
}

Scales16 default_scales16(GyroUnit unit) noexcept {
  lpbus::DataFormat fmt;
  fmt.precision32 = false;
  fmt.radians = unit == GyroUnit::kRad;
  Scales16 s{};
  for (int b = 0; b < static_cast<int>(lpbus::kOutputCount); ++b)
    s[static_cast<std::size_t>(b)] = lpbus::scale16(b, fmt);
  return s;
}

std::string_view scale_key(int output) noexcept {
  if (output < 0 || output >= static_cast<int>(lpbus::kOutputCount)) return {};
  return kKeys[static_cast<std::size_t>(output)];
}

Status validate(const CanConfig& cfg) {
  if (cfg.node_id < 1 || cfg.node_id > 127) return fail(cfg_text("--can-node-id", cfg.node_id) + ": expected 1..127");
  if (cfg.mode == Mode::kSequential && cfg.start_id + cfg.node_id + kFramesPerCycle - 1 > kSffMask) {
    return fail(cfg_text("--can-start-id", cfg.start_id) + " with node id " + std::to_string(cfg.node_id) +
                ": the last frame id exceeds 0x7FF (expected start id + node id + 3 <= 0x7FF)");
  }
  if (cfg.rate_hz < 1 || cfg.rate_hz > 1000) return fail(cfg_text("--rate", cfg.rate_hz) + ": expected 1..1000 Hz");
  for (int c = 0; c < kChannels; ++c) {
    const std::uint8_t code = cfg.mapping[static_cast<std::size_t>(c)];
    if (code > kMaxCode)
      return fail("--can-mapping: channel " + std::to_string(c + 1) + " code " + std::to_string(code) +
                  ": expected an IG1 code 0..45");
    if (cfg.precision == Precision::k32 && c >= kFloatChannels && code != 0)
      return fail("--can-mapping: channel " + std::to_string(c + 1) + " (" + code_name(code) +
                  ") does not travel in 32-bit precision: only channels 1..8 do (give 0 from channel 9 on)");
  }
  for (int b = 0; b < static_cast<int>(lpbus::kOutputCount); ++b) {
    const float s = cfg.scales16[static_cast<std::size_t>(b)];
    if (!std::isfinite(s) || s <= 0)
      return fail("--can-scales: " + std::string(kNames[static_cast<std::size_t>(b)]) +
                  ": expected a finite scale > 0");
  }
  const Feeds f = derive_feeds(cfg);
  if (f.acc < 0 && f.gyr < 0)
    return fail("--can-mapping: maps no complete acc or gyro triad (e.g. 1,2,3 acc raw, 7,8,9 gyro I raw)");
  return {};
}

Expected<std::array<std::uint8_t, kChannels>> parse_mapping(std::string_view text) {
  std::array<std::uint8_t, kChannels> m{};
  if (text.empty()) return fail("--can-mapping '': expected up to 16 comma-separated IG1 codes 0..45");
  std::size_t pos = 0;
  int c = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view item = text.substr(pos, comma - pos);
    if (c >= kChannels) return fail("--can-mapping '" + std::string(text) + "': more than 16 channels");
    unsigned v = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || v > kMaxCode)
      return fail("--can-mapping '" + std::string(text) + "': channel " + std::to_string(c + 1) + " '" +
                  std::string(item) + "': expected an IG1 code 0..45");
    m[static_cast<std::size_t>(c++)] = static_cast<std::uint8_t>(v);
    pos = comma + 1;
  }
  return m;
}

Status parse_scales(std::string_view text, Scales16& scales) {
  Scales16 s = scales;
  std::size_t pos = 0;
  if (text.empty()) return fail("--can-scales '': expected KEY=VALUE[,KEY=VALUE...]");
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view item = text.substr(pos, comma - pos);
    const std::size_t eq = item.find('=');
    const std::string_view key = item.substr(0, eq);
    const std::string value(eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1));
    char* end = nullptr;
    const double v = value.empty() ? 0.0 : std::strtod(value.c_str(), &end);
    if (eq == std::string_view::npos || value.empty() || *end != '\0' || !std::isfinite(v) || v <= 0 || v > 1e9)
      return fail("--can-scales '" + std::string(item) + "': expected KEY=VALUE, VALUE a 16-bit scale in (0, 1e9]");
    std::uint32_t outputs = 0;
    if (key == "acc") {
      outputs = (1u << lpbus::kAccRaw) | (1u << lpbus::kAccCalibrated) | (1u << lpbus::kLinearAcc);
    } else if (key == "gyro") {
      outputs = 0xFCu | (1u << lpbus::kAngularVelocity);
    } else if (key == "mag") {
      outputs = (1u << lpbus::kMagRaw) | (1u << lpbus::kMagCalibrated);
    } else {
      for (int b = 0; b < static_cast<int>(lpbus::kOutputCount); ++b) {
        if (!kKeys[static_cast<std::size_t>(b)].empty() && kKeys[static_cast<std::size_t>(b)] == key) outputs = 1u << b;
      }
    }
    if (outputs == 0)
      return fail("--can-scales '" + std::string(item) + "': unknown key '" + std::string(key) +
                  "' (expected acc, gyro, mag or an output such as gyro_i_raw, quaternion, temperature)");
    for (int b = 0; b < static_cast<int>(lpbus::kOutputCount); ++b) {
      if ((outputs >> b) & 1u) s[static_cast<std::size_t>(b)] = static_cast<float>(v);
    }
    pos = comma + 1;
  }
  scales = s;
  return {};
}

std::uint32_t frame_id(const CanConfig& cfg, int j) noexcept {
  return cfg.mode == Mode::kCanOpen ? kTpdoBase[static_cast<std::size_t>(j)] + cfg.node_id
                                    : cfg.start_id + cfg.node_id + static_cast<std::uint32_t>(j);
}

int frame_index(const CanConfig& cfg, std::uint32_t id, std::uint32_t node) noexcept {
  if (cfg.mode == Mode::kCanOpen) {
    for (int j = 0; j < kFramesPerCycle; ++j) {
      if (id == kTpdoBase[static_cast<std::size_t>(j)] + node) return j;
    }
    return -1;
  }
  const std::uint32_t first = cfg.start_id + node;
  return id >= first && id < first + kFramesPerCycle ? static_cast<int>(id - first) : -1;
}

Feeds derive_feeds(const CanConfig& cfg) noexcept {
  // channel of (output, component), -1 when not mapped (or not on the wire in 32-bit mode)
  std::array<std::array<std::int8_t, 4>, lpbus::kOutputCount> where{};
  for (auto& w : where) w.fill(-1);
  for (int c = 0; c < channels_on_wire(cfg.precision); ++c) {
    const CodeInfo ci = code_info(cfg.mapping[static_cast<std::size_t>(c)]);
    if (ci.output < 0) continue;
    auto& w = where[static_cast<std::size_t>(ci.output)][static_cast<std::size_t>(ci.component)];
    if (w < 0) w = static_cast<std::int8_t>(c);  // the first channel carrying it
  }
  auto triad = [&](int output) {
    return where[static_cast<std::size_t>(output)][2] >= 0 && where[static_cast<std::size_t>(output)][1] >= 0 &&
           where[static_cast<std::size_t>(output)][0] >= 0;
  };
  Feeds f;
  for (int o : {lpbus::kAccCalibrated, lpbus::kAccRaw}) {
    if (triad(o)) {
      f.acc = o;
      break;
    }
  }
  for (int o : {lpbus::kGyrIAlignCalibrated, lpbus::kGyrIIAlignCalibrated, lpbus::kGyrIBiasCalibrated,
                lpbus::kGyrIIBiasCalibrated, lpbus::kAngularVelocity, lpbus::kGyrIRaw, lpbus::kGyrIIRaw}) {
    if (triad(o)) {
      f.gyr = o;
      break;
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (f.acc >= 0) f.acc_channel[i] = where[static_cast<std::size_t>(f.acc)][i];
    if (f.gyr >= 0) f.gyr_channel[i] = where[static_cast<std::size_t>(f.gyr)][i];
  }
  return f;
}

std::string describe_feeds(const CanConfig& cfg) {
  const Feeds f = derive_feeds(cfg);
  auto one = [](int output, const std::array<std::int8_t, 3>& ch) {
    if (output < 0) return std::string("none");
    return std::string(kNames[static_cast<std::size_t>(output)]) + " (channels " + std::to_string(ch[0] + 1) + "," +
           std::to_string(ch[1] + 1) + "," + std::to_string(ch[2] + 1) + ")";
  };
  return "acc: " + one(f.acc, f.acc_channel) + ", gyro: " + one(f.gyr, f.gyr_channel);
}

FedScales fed_scales(const CanConfig& cfg) noexcept {
  FedScales s;
  s.radians = cfg.gyro_unit == GyroUnit::kRad;
  if (cfg.precision != Precision::k16) return s;
  const Feeds f = derive_feeds(cfg);
  if (f.acc >= 0) s.acc = cfg.scales16[static_cast<std::size_t>(f.acc)];
  if (f.gyr >= 0) s.gyr = cfg.scales16[static_cast<std::size_t>(f.gyr)];
  return s;
}

// ---- Decoder ----------------------------------------------------------------------------------------------------

namespace {
clock::ClockMapperConfig clock_config(const CanConfig& cfg) noexcept {
  clock::ClockMapperConfig c;
  c.stream_rate_hz = cfg.rate_hz;
  c.tick_ns = 1'000'000'000LL / (cfg.rate_hz > 0 ? cfg.rate_hz : 1);
  return c;
}
}  // namespace

Decoder::Decoder(const CanConfig& cfg) noexcept
    : cfg_(cfg), feeds_(derive_feeds(cfg)), clock_(clock_config(cfg)), period_ns_(clock_config(cfg).tick_ns) {}

void Decoder::restart() noexcept {
  next_ = 0;
  discarding_ = false;
  synced_ = false;
  highest_ = -1;
}

void Decoder::break_cycle() noexcept {
  if (!discarding_) {
    ++c_.incomplete_cycles;
    ++broken_since_;
  }
  discarding_ = true;
  next_ = 0;
}

void Decoder::count_error(const Frame& f) noexcept {
  ++c_.error_frames;
  bool named = false;
  if (f.id & kErrBusOff) {
    ++c_.err_bus_off;
    named = true;
  }
  if (f.id & kErrController) {
    const std::uint8_t d1 = f.len > 1 ? f.data[1] : 0;
    if (d1 & (kCtrlRxPassive | kCtrlTxPassive)) {
      ++c_.err_passive;
      named = true;
    }
    if (d1 & (kCtrlRxWarning | kCtrlTxWarning)) {
      ++c_.err_warning;
      named = true;
    }
  }
  if (f.id & kErrLostArbitration) {
    ++c_.err_lost_arbitration;
    named = true;
  }
  if (f.id & (kErrProtocol | kErrBusError)) {
    ++c_.err_protocol;
    named = true;
  }
  if (f.id & kErrNoAck) {
    ++c_.err_no_ack;
    named = true;
  }
  if (!named) ++c_.err_other;
}

bool Decoder::feed(const Frame& f, ImuSample& out) noexcept {
  ++c_.frames;
  if (f.err) {
    count_error(f);
    return false;
  }
  if (f.rtr) {
    ++c_.remote;
    return false;
  }
  if (f.ext) {
    ++c_.extended;
    return false;
  }
  const std::uint32_t id = f.id & kSffMask;
  if (id == heartbeat_id(cfg_)) {
    ++c_.heartbeats;
    const std::uint8_t state = f.len > 0 ? f.data[0] : 0;
    if (hb_.seen && state != hb_.state) ++c_.heartbeat_changes;
    hb_ = Heartbeat{true, state, f.rx_time_ns};
    return false;
  }
  const int j = frame_index(cfg_, id, cfg_.node_id);
  if (j < 0) {
    bool foreign = id > kHeartbeatBase && id <= kHeartbeatBase + 127;
    for (std::uint32_t n = 1; !foreign && n <= 127; ++n) foreign = n != cfg_.node_id && frame_index(cfg_, id, n) >= 0;
    if (foreign) {
      ++c_.foreign_node;
    } else {
      ++c_.other_id;
    }
    return false;
  }
  if (f.len != 8) {
    ++c_.bad_length;
    if (synced_) break_cycle();
    return false;
  }
  if (j == 0) {
    if (next_ != 0) break_cycle();  // the previous cycle never finished
    discarding_ = false;
    synced_ = true;
    highest_ = 0;
  } else if (!synced_) {
    return false;  // joined mid-cycle (start-up, reconnect)
  } else {
    if (j <= highest_) ++c_.out_of_order;  // behind a frame of this cycle already seen
    highest_ = std::max(highest_, j);
    if (discarding_) return false;  // the rest of a broken cycle
    if (j != next_) {
      break_cycle();
      return false;
    }
  }
  ++c_.cycle_frames;
  cycle_[static_cast<std::size_t>(j)] = f.data;
  next_ = j + 1;
  cycle_rx_ = f.rx_time_ns;
  if (next_ < kFramesPerCycle) return false;
  next_ = 0;
  highest_ = -1;
  return finish(out);
}

bool Decoder::finish(ImuSample& out) noexcept {
  out = ImuSample{};
  const bool counts = cfg_.precision == Precision::k16;
  auto value = [&](int channel, std::int16_t& raw) -> float {
    const Slot s = slot(channel, cfg_.precision);
    const std::uint8_t* p = cycle_[static_cast<std::size_t>(s.frame)].data() + s.offset;
    if (!counts) return std::bit_cast<float>(load_u32(p));
    raw = static_cast<std::int16_t>(load_u16(p));
    const std::uint8_t code = cfg_.mapping[static_cast<std::size_t>(channel)];
    return static_cast<float>(raw) / cfg_.scales16[static_cast<std::size_t>(code_info(code).output)];
  };
  std::uint32_t flags = counts ? static_cast<std::uint32_t>(kFlagRawCounts) : 0u;
  if (feeds_.acc >= 0) {
    flags |= kFlagAcc;
    for (std::size_t i = 0; i < 3; ++i) {
      std::int16_t raw = 0;
      const float g = value(feeds_.acc_channel[i], raw);
      out.acc[i] = static_cast<float>(static_cast<double>(g) * kStandardGravity);
      out.acc_counts[i] = raw;
    }
  }
  if (feeds_.gyr >= 0) {
    flags |= kFlagGyr;
    if (is_gyro_ii(feeds_.gyr)) flags |= kFlagGyrII;
    const double to_rad = cfg_.gyro_unit == GyroUnit::kRad ? 1.0 : kDegToRad;
    for (std::size_t i = 0; i < 3; ++i) {
      std::int16_t raw = 0;
      const float w = value(feeds_.gyr_channel[i], raw);
      out.gyr[i] = static_cast<float>(static_cast<double>(w) * to_rad);
      out.gyr_counts[i] = raw;
    }
  }
  // float32 bits that are NaN/inf are no measurement (a device fault: CAN's CRC makes corruption unlikely): the cycle
  // is dropped like a broken one, so the next sample carries the gap (found by fuzz_candump).
  for (std::size_t i = 0; i < 3; ++i) {
    if (((flags & kFlagAcc) != 0 && !std::isfinite(out.acc[i])) ||
        ((flags & kFlagGyr) != 0 && !std::isfinite(out.gyr[i]))) {
      ++c_.non_finite;
      ++broken_since_;
      out = ImuSample{};
      return false;
    }
  }
  // Index: one more than the last sample, plus the cycles seen broken since, or what the receive times say passed.
  const Nanoseconds rx = cycle_rx_;
  std::int64_t step = 1 + static_cast<std::int64_t>(broken_since_);
  // Receive times more than an hour apart are another recording (a merged or resumed log), not a gap of millions
  // of samples: the mapping restarts, as at a sensor reset on serial (TickUnwrapper's 1 h limit).
  bool jumped = false;
  if (have_last_ && rx > 0 && last_rx_ > 0 && rx > last_rx_) {
    if (rx - last_rx_ > kMaxGapNs) {
      jumped = true;
    } else {
      const std::int64_t by_time = (rx - last_rx_ + period_ns_ / 2) / period_ns_;
      if (by_time > step) step = by_time;
    }
  }
  if (!have_last_) step = 0;
  index_ += step;
  sequence_ += static_cast<std::uint32_t>(step);
  broken_since_ = 0;
  have_last_ = true;
  last_rx_ = rx;
  const clock::MappedTime m = clock_.map(index_, jumped, rx);
  if (m.reset) {
    flags |= kFlagSensorReset;
    ++c_.time_jumps;
  }
  // Broken cycles are samples lost whatever the receive times say: a burst delivered at once, or times that step
  // back (a merged log), make the mapper see a re-set clock instead of a gap (found by fuzz_candump).
  const std::uint64_t missing = std::max<std::uint64_t>(m.missing, step > 1 ? static_cast<std::uint64_t>(step - 1) : 0);
  if (m.gap || missing > 0) {
    flags |= kFlagGapBefore;
    ++c_.gaps;
    c_.samples_missing += missing;
  }
  out.host_time_ns = rx;
  out.sensor_time_ns = m.sensor_time_ns;
  out.sequence = sequence_;
  out.sensor_ticks = static_cast<std::uint32_t>(index_);
  out.flags = flags;
  ++c_.samples;
  return true;
}

// ---- Encoder ----------------------------------------------------------------------------------------------------

ChannelValues channels_from(const lpbus::ImuData& data, const CanConfig& cfg) noexcept {
  ChannelValues v{};
  for (int c = 0; c < kChannels; ++c) {
    const CodeInfo ci = code_info(cfg.mapping[static_cast<std::size_t>(c)]);
    if (ci.output < 0) continue;
    v[static_cast<std::size_t>(c)] =
        data.value[static_cast<std::size_t>(ci.output)][static_cast<std::size_t>(ci.component)];
  }
  return v;
}

void encode_cycle(const ChannelValues& values, const CanConfig& cfg, std::array<Frame, kFramesPerCycle>& out) noexcept {
  for (int j = 0; j < kFramesPerCycle; ++j) {
    Frame& f = out[static_cast<std::size_t>(j)];
    f = Frame{};
    f.id = frame_id(cfg, j);
    f.len = 8;
  }
  for (int c = 0; c < channels_on_wire(cfg.precision); ++c) {
    const std::uint8_t code = cfg.mapping[static_cast<std::size_t>(c)];
    const CodeInfo ci = code_info(code);
    if (ci.output < 0) continue;
    const Slot s = slot(c, cfg.precision);
    std::uint8_t* p = out[static_cast<std::size_t>(s.frame)].data.data() + s.offset;
    const double v = values[static_cast<std::size_t>(c)];
    if (cfg.precision == Precision::k32) {
      store_u32(p, std::bit_cast<std::uint32_t>(static_cast<float>(v)));
      continue;
    }
    double x = std::nearbyint(v * static_cast<double>(cfg.scales16[static_cast<std::size_t>(ci.output)]));
    if (!(x >= -32768.0)) x = std::isnan(x) ? 0.0 : -32768.0;
    if (x > 32767.0) x = 32767.0;
    store_u16(p, static_cast<std::uint16_t>(static_cast<std::int16_t>(x)));
  }
}

Frame heartbeat_frame(const CanConfig& cfg, std::uint8_t state) noexcept {
  Frame f;
  f.id = heartbeat_id(cfg);
  f.len = 1;
  f.data[0] = state;
  return f;
}

}  // namespace imurt::can
