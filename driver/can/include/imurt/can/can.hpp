// The IG1-CAN output (docs/can.md; facts in ../shared/docs/ig1-protocol.md section 5): frames, configuration, the
// 16-entry channel mapping, the 16-bit scale table, the decoder (frames in, samples and counters out) and the
// simulator's encoder. Pure code: no OS call, no allocation, no exception in Decoder::feed, the encoders or the
// id helpers; configuration checks (validate) return Status on the control path.
// Thread context: a Decoder is used by one thread (the driver thread, or a replay's caller).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "imurt/clock/clock_map.hpp"
#include "imurt/core/counters.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"

namespace imurt::can {

/// One classic CAN frame as the kernel hands it over (struct can_frame without its flag bits in the id).
struct Frame {
  std::uint32_t id = 0;  ///< 11-bit (or 29-bit when ext) identifier; error frames: the error class bits
  bool ext = false;      ///< extended (29-bit) identifier
  bool rtr = false;      ///< remote transmission request
  bool err = false;      ///< error frame (CAN_ERR_FLAG): id = class bits, data = details (linux/can/error.h)
  std::uint8_t len = 0;  ///< data length, 0..8
  std::array<std::uint8_t, 8> data{};
  Nanoseconds rx_time_ns = 0;  ///< receive time (kernel timestamp, CLOCK_REALTIME of the log, or mapped; 0: none)
};

inline constexpr std::uint32_t kSffMask = 0x7FF;
inline constexpr std::uint32_t kEffMask = 0x1FFFFFFF;
inline constexpr std::uint32_t kErrFlag = 0x20000000;  ///< CAN_ERR_FLAG (as it appears in a log's 8-digit id)
inline constexpr std::uint32_t kErrMask = 0x1FFFFFFF;  ///< CAN_ERR_MASK

/// Error-frame classes (the id bits of an error frame, linux/can/error.h CAN_ERR_*; can_source static_asserts them
/// against the kernel header).
enum ErrorClass : std::uint32_t {
  kErrTxTimeout = 0x001,
  kErrLostArbitration = 0x002,
  kErrController = 0x004,  ///< data[1]: CAN_ERR_CRTL_* (warning, passive, overflow)
  kErrProtocol = 0x008,
  kErrTransceiver = 0x010,
  kErrNoAck = 0x020,
  kErrBusOff = 0x040,
  kErrBusError = 0x080,
  kErrRestarted = 0x100,
};
/// data[1] bits of a controller error (CAN_ERR_CRTL_*).
inline constexpr std::uint8_t kCtrlRxOverflow = 0x01, kCtrlTxOverflow = 0x02, kCtrlRxWarning = 0x04,
                              kCtrlTxWarning = 0x08, kCtrlRxPassive = 0x10, kCtrlTxPassive = 0x20;

enum class Mode : std::uint8_t { kCanOpen = 0, kSequential = 1 };  ///< the SET_CAN_MODE values
enum class Precision : std::uint8_t { k16 = 0, k32 = 1 };          ///< the SET_CAN_DATA_PRECISION values
enum class GyroUnit : std::uint8_t { kDeg, kRad };                 ///< float/16-bit unit of angles (SET_DEGRAD_OUTPUT)

inline constexpr int kChannels = 16;       ///< entries of the CAN mapping
inline constexpr int kFramesPerCycle = 4;  ///< TPDO1..4, or StartID + node .. + 3
inline constexpr int kMaxCode = 45;        ///< highest IG1 channel code (temperature)
inline constexpr int kFloatChannels = 8;   ///< 32-bit: channels 1..8 travel (2 per frame)
inline constexpr std::uint32_t kDefaultStartId = 0x514;
inline constexpr std::uint32_t kHeartbeatBase = 0x700;
inline constexpr std::array<std::uint32_t, kFramesPerCycle> kTpdoBase = {0x180, 0x280, 0x380, 0x480};
inline constexpr std::uint8_t kNmtOperational = 0x05;  ///< heartbeat state byte of an operational CANopen node

/// IG1 channel code -> the LPBUS output it carries (lpbus::OutputBit) and the component (x,y,z or w,x,y,z).
/// Code 0 (unused) and codes above 45 give output -1.
struct CodeInfo {
  int output = -1;
  int component = 0;
};
CodeInfo code_info(std::uint32_t code) noexcept;
/// "acc raw x", "quaternion w", "temperature", "unused", or "invalid".
std::string code_name(std::uint32_t code);

/// Value = int16 / scale per LPBUS output (index lpbus::OutputBit). default_scales16() is LPBUS section 3's table.
using Scales16 = std::array<float, lpbus::kOutputCount>;
Scales16 default_scales16(GyroUnit unit) noexcept;

/// What the device was configured to send (the SET_CAN_* registers) and how to read it.
struct CanConfig {
  Mode mode = Mode::kCanOpen;
  std::uint8_t node_id = 1;                  ///< 1..127 (the IMU id)
  std::uint32_t start_id = kDefaultStartId;  ///< sequential: first frame at start_id + node_id
  Precision precision = Precision::k16;
  /// IG1 codes per channel; default acc raw x,y,z, gyro I raw x,y,z, temperature (fits 32-bit's 8 channels).
  std::array<std::uint8_t, kChannels> mapping{1, 2, 3, 7, 8, 9, 45};
  GyroUnit gyro_unit = GyroUnit::kDeg;
  Scales16 scales16 = default_scales16(GyroUnit::kDeg);  ///< 16-bit only; must match gyro_unit's defaults or be given
  std::uint32_t rate_hz = 100;                           ///< cycle (sample) rate, 1..1000 Hz: the clock model's period
};

/// Checks every field; the error names the field as the CLI spells it (--can-node-id ...) and the accepted range.
[[nodiscard]] Status validate(const CanConfig& cfg);

/// "--can-mapping" text: up to 16 comma-separated IG1 codes 0..45 in channel order (missing ones are 0).
[[nodiscard]] Expected<std::array<std::uint8_t, kChannels>> parse_mapping(std::string_view text);
/// "--can-scales" text: comma-separated KEY=VALUE applied on top of `scales`. KEY is an output (acc_raw,
/// acc_calibrated, gyro_i_raw, gyro_ii_raw, gyro_i_bias, gyro_ii_bias, gyro_i_align, gyro_ii_align, mag_raw,
/// mag_calibrated, angular_velocity, quaternion, euler, linear_acc, pressure, temperature) or a group (acc: raw,
/// calibrated and linear; gyro: the six gyro outputs and angular velocity; mag: both). VALUE: finite, > 0.
[[nodiscard]] Status parse_scales(std::string_view text, Scales16& scales);
/// Name of an output as parse_scales spells it ("gyro_i_raw"); "" for the altitude (not on CAN) and invalid bits.
std::string_view scale_key(int output) noexcept;

/// CAN id of frame j (0..3) of the configured node.
std::uint32_t frame_id(const CanConfig& cfg, int j) noexcept;
/// CAN id of the node's heartbeat.
inline std::uint32_t heartbeat_id(const CanConfig& cfg) noexcept {
  return kHeartbeatBase + cfg.node_id;
}
/// Frame index 0..3 of an id for node `node` (-1: not a data id of that node).
int frame_index(const CanConfig& cfg, std::uint32_t id, std::uint32_t node) noexcept;

/// Which mapped outputs feed the sample: calibrated before raw where both are mapped (a triad counts only when all
/// three axes are mapped). -1: none.
struct Feeds {
  int acc = -1;  ///< lpbus::kAccCalibrated or kAccRaw
  int gyr = -1;  ///< gyro I/II alignment- or bias-calibrated, angular velocity, gyro I/II raw (in that order)
  std::array<std::int8_t, 3> acc_channel{-1, -1, -1};  ///< channel index 0..15 per axis
  std::array<std::int8_t, 3> gyr_channel{-1, -1, -1};
};
Feeds derive_feeds(const CanConfig& cfg) noexcept;
/// "acc calibrated (channels 4-6), gyro I raw (channels 7-9)" for headers and logs.
std::string describe_feeds(const CanConfig& cfg);

/// 16-bit wire scales of the fed acc and gyro (counts per g, counts per deg/s or rad/s) for the fixed-point
/// corrector; 0 when the output is not fed or the precision is 32-bit.
struct FedScales {
  double acc = 0;
  double gyr = 0;
  bool radians = false;
};
FedScales fed_scales(const CanConfig& cfg) noexcept;

/// The decoder's counters (meanings: kDecoderCounters). frames == the sum of the per-kind frame counters.
struct DecoderCounters {
  std::uint64_t frames = 0;
  std::uint64_t cycle_frames = 0;
  std::uint64_t samples = 0;
  std::uint64_t incomplete_cycles = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t heartbeat_changes = 0;
  std::uint64_t foreign_node = 0;
  std::uint64_t other_id = 0;
  std::uint64_t extended = 0;
  std::uint64_t remote = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t err_bus_off = 0;
  std::uint64_t err_passive = 0;
  std::uint64_t err_warning = 0;
  std::uint64_t err_lost_arbitration = 0;
  std::uint64_t err_protocol = 0;
  std::uint64_t err_no_ack = 0;
  std::uint64_t err_other = 0;
  std::uint64_t non_finite = 0;
  std::uint64_t time_jumps = 0;
  std::uint64_t gaps = 0;
  std::uint64_t samples_missing = 0;
};

inline constexpr auto kDecoderCounters = std::to_array<Counter<DecoderCounters>>({
    {&DecoderCounters::frames, "frames", "frames", "every frame fed to the decoder"},
    {&DecoderCounters::cycle_frames, "cycle_frames", "frames", "data frames of the node, in order"},
    {&DecoderCounters::samples, "samples", "samples", "complete cycles decoded into samples"},
    {&DecoderCounters::incomplete_cycles, "incomplete_cycles", "cycles",
     "cycles missing a frame (dropped, never mixed with the next cycle)"},
    {&DecoderCounters::out_of_order, "out_of_order", "frames", "data frames of the node arriving out of order"},
    {&DecoderCounters::bad_length, "bad_length", "frames", "data frames of the node with a DLC other than 8"},
    {&DecoderCounters::heartbeats, "heartbeats", "frames", "heartbeats of the node (0x700 + node id)"},
    {&DecoderCounters::heartbeat_changes, "heartbeat_changes", "events", "changes of the heartbeat state byte"},
    {&DecoderCounters::foreign_node, "foreign_node", "frames", "data or heartbeat frames of another node id"},
    {&DecoderCounters::other_id, "other_id", "frames", "standard data frames of any other id"},
    {&DecoderCounters::extended, "extended", "frames", "extended (29-bit) frames, ignored"},
    {&DecoderCounters::remote, "remote", "frames", "remote (RTR) frames, ignored"},
    {&DecoderCounters::error_frames, "error_frames", "frames", "error frames (CAN_ERR_FLAG), by class below"},
    {&DecoderCounters::err_bus_off, "err_bus_off", "frames", "error frames: bus off"},
    {&DecoderCounters::err_passive, "err_passive", "frames", "error frames: controller error passive (rx or tx)"},
    {&DecoderCounters::err_warning, "err_warning", "frames", "error frames: controller error warning (rx or tx)"},
    {&DecoderCounters::err_lost_arbitration, "err_lost_arbitration", "frames", "error frames: lost arbitration"},
    {&DecoderCounters::err_protocol, "err_protocol", "frames", "error frames: protocol violation or bus error"},
    {&DecoderCounters::err_no_ack, "err_no_ack", "frames", "error frames: no ACK on transmission"},
    {&DecoderCounters::err_other, "err_other", "frames",
     "error frames: any other class (tx timeout, transceiver, overflow, restarted)"},
    {&DecoderCounters::non_finite, "non_finite", "cycles",
     "32-bit cycles whose acc/gyro are NaN/inf (or overflow in SI): dropped, a gap"},
    {&DecoderCounters::time_jumps, "time_jumps", "events",
     "receive times that jumped (over 1 h forward, or back as a re-set clock): the time mapping restarts, sample "
     "flagged kFlagSensorReset"},
    {&DecoderCounters::gaps, "gaps", "events", "gaps in the sample index (samples flagged kFlagGapBefore)"},
    {&DecoderCounters::samples_missing, "samples_missing", "samples", "samples missing in those gaps"},
});
constexpr const auto& counter_table(const DecoderCounters*) noexcept {
  return kDecoderCounters;
}

/// Heartbeat state of the node as last seen.
struct Heartbeat {
  bool seen = false;
  std::uint8_t state = 0;  ///< byte 0 (0x05 operational, 0x7F pre-operational, 0x04 stopped, 0x00 boot-up)
  Nanoseconds rx_time_ns = 0;
};

/// Frames in, samples out. A sample is assembled from the four frames of one cycle, in order (frame 0 first); a
/// cycle that misses a frame or has one out of order gives no sample and is counted, and the decoder waits for the
/// next frame 0. Time: CAN carries no sensor time, so a sample's index advances by the cycles that the receive
/// times say were missed (round(dt / period), at least 1 + the broken cycles seen since), and sensor_time_ns is
/// index x period fitted to the receive times' lower envelope (clock::ClockMapper); host_time_ns is the receipt of
/// the cycle's last frame. Without receive times (rx_time_ns 0) only broken cycles advance the index.
/// Samples: acc in m/s^2 (g x kStandardGravity), gyr in rad/s; in 16-bit mode acc_counts / gyr_counts hold the
/// wire int16 of the fed outputs and kFlagRawCounts is set (scales: fed_scales()). sensor_ticks = index (low 32 bits).
class Decoder {
 public:
  /// cfg must pass validate().
  explicit Decoder(const CanConfig& cfg) noexcept;
  /// Feeds one frame. Returns true when it completed a sample (then *out holds it; sequence counts samples from 0,
  /// advancing by 1 + missing as the serial session's does). No allocation.
  bool feed(const Frame& f, ImuSample& out) noexcept;
  /// Forgets a partial cycle (after a reconnect: the next cycle starts at a frame 0, unnoticed mid-cycle frames are
  /// no fault). The time model continues: the receive times count the cycles lost in the outage (a gap).
  void restart() noexcept;

  [[nodiscard]] const DecoderCounters& counters() const noexcept { return c_; }
  [[nodiscard]] const Heartbeat& heartbeat() const noexcept { return hb_; }
  [[nodiscard]] const Feeds& feeds() const noexcept { return feeds_; }
  [[nodiscard]] const CanConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const clock::ClockMapper& clock() const noexcept { return clock_; }

 private:
  void count_error(const Frame& f) noexcept;
  void break_cycle() noexcept;
  bool finish(ImuSample& out) noexcept;

  CanConfig cfg_;
  Feeds feeds_;
  clock::ClockMapper clock_;
  Nanoseconds period_ns_;
  std::array<std::array<std::uint8_t, 8>, kFramesPerCycle> cycle_{};
  int next_ = 0;             // frame index expected next
  bool discarding_ = false;  // a broken cycle: wait for the next frame 0
  bool synced_ = false;      // a frame 0 was seen since the start / restart()
  int highest_ = -1;         // highest frame index seen in this cycle (-1: none yet)
  std::uint64_t broken_since_ = 0;
  bool have_last_ = false;
  std::int64_t index_ = 0;
  Nanoseconds last_rx_ = 0;
  Nanoseconds cycle_rx_ = 0;
  std::uint32_t sequence_ = 0;
  DecoderCounters c_{};
  Heartbeat hb_{};
};

/// Channel values of one cycle in wire units (g, deg/s or rad/s, uT, ...), index = channel 0..15.
using ChannelValues = std::array<double, kChannels>;

/// The channel values the mapping asks for, from decoded LPBUS data (the simulator: one physical model for both
/// outputs). Unused channels are 0.
ChannelValues channels_from(const lpbus::ImuData& data, const CanConfig& cfg) noexcept;

/// Encodes one cycle into four frames (ids per mode and node, DLC 8, zero-filled): 16-bit values rounded to
/// nearest and saturated (NaN sends 0), 32-bit as float32 (channels 1..8). rx_time_ns is left 0.
void encode_cycle(const ChannelValues& values, const CanConfig& cfg, std::array<Frame, kFramesPerCycle>& out) noexcept;
/// The node's heartbeat frame: one byte, the state.
Frame heartbeat_frame(const CanConfig& cfg, std::uint8_t state = kNmtOperational) noexcept;

}  // namespace imurt::can
