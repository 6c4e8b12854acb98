// The device session: connect handshake, streaming, stall detection and reconnect with backoff (docs/driver.md).
// State machine (PX4 style): connecting -> configuring -> streaming -> (hang-up / stall) -> reconnecting -> ...
// Every decoded data frame becomes an ImuSample: lpbus::to_sample (SI units), host receive time, sensor time mapped
// onto CLOCK_MONOTONIC (ClockMapper), a sequence number that advances by 1 + missing samples; then SampleSink.
// Thread context: run()/connect()/poll() on ONE thread (the driver thread); stats() and request_stop() from any
// thread. After connect, no allocation, lock, exception or log per sample.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "imurt/clock/clock_map.hpp"
#include "imurt/core/counters.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/core/identity.hpp"
#include "imurt/core/source.hpp"
#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/lpbus/plausibility.hpp"
#include "imurt/session/read_schedule.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::session {

/// Default transmit mask: acc raw + gyro I raw + temperature.
inline constexpr std::uint32_t kDefaultMask =
    (1u << lpbus::kAccRaw) | (1u << lpbus::kGyrIRaw) | (1u << lpbus::kTemperature);

/// The IG1-CAN's CAN output registers, written over the serial port during the handshake (configuration stays on
/// the serial port: docs/can.md). The CAN node id is the device's IMU id (SET_IMU_ID), which the session leaves as
/// it is and reads back (GET_IMU_ID) so a mismatch with the CAN listener's node id is reported.
struct CanOutputSettings {
  std::uint32_t mode = 0;                   ///< SET_CAN_MODE (116): 0 CANopen, 1 sequential
  std::uint32_t start_id = 0x514;           ///< SET_CAN_START_ID (110)
  std::uint32_t precision = 0;              ///< SET_CAN_DATA_PRECISION (114): 0 16-bit, 1 32-bit
  std::uint32_t baud_kbps = 500;            ///< SET_CAN_BAUDRATE (112): 125, 250, 500, 800, 1000
  std::uint32_t heartbeat = 1;              ///< SET_CAN_HEARTBEAT (120): 0, 1, 2, 5, 10 = 0.5, 1, 2, 5, 10 s
  std::array<std::uint32_t, 16> mapping{};  ///< SET_CAN_MAPPING (118): IG1 channel codes 0..45
  std::uint32_t node_id = 1;                ///< expected GET_IMU_ID (33); the session fails when it differs
};

struct SessionConfig {
  std::uint16_t sensor_id = 1;  ///< id written into host frames (the sensor's default id)
  bool configure = true;        ///< false: no handshake, the device (or capture) already sends `format`
  lpbus::DataFormat format{kDefaultMask, true, true, 100.f};  ///< what to configure: radians always (SI downstream)
  std::uint32_t stream_rate_hz = 100;  ///< SET_STREAM_FREQ; also the expected step for gap detection
  lpbus::GyroSource gyro = lpbus::GyroSource::kAuto;
  std::uint32_t baud = 921600;                     ///< for messages only (the transport owns the line settings)
  Nanoseconds ack_timeout_ns = 150'000'000;        ///< wait for ACK / GET reply
  int retries = 3;                                 ///< extra tries per request after a timeout
  Nanoseconds stall_timeout_ns = 250'000'000;      ///< no data frame for this long: one stall counted
  Nanoseconds reconnect_after_ns = 2'000'000'000;  ///< no data frame for this long: reconnect
  Nanoseconds backoff_initial_ns = 50'000'000;     ///< first wait before reopening after a hang-up
  /// Backoff doubles up to this. Short, so that a device that comes back is streaming again well within 1 s
  /// (a reopen of an absent port is one failed open(2): cheap to retry four times a second).
  Nanoseconds backoff_max_ns = 250'000'000;
  Nanoseconds give_up_after_ns = 0;  ///< stop reconnecting after this long disconnected; 0: never
  /// While waiting to reopen a port that is absent (its path does not exist), look for it this often (one stat(2))
  /// and reopen as soon as it appears instead of at the end of the backoff. 0: backoff only. Never per sample.
  Nanoseconds path_poll_ns = 10'000'000;
  /// A reconnect must find the device of the first connect (same model and serial, when it reports them): another
  /// unit on the port is not streamed as this one (counted in foreign_devices, retried with backoff).
  bool require_same_device = true;
  /// configure: a device that restarts while streaming (its counter resets and the next this many samples follow on
  /// from the new count, or this many data frames in a row do not fit the format) has lost its unsaved settings:
  /// the session configures it again (counted in restarts). 0: never.
  int restart_confirm_frames = 5;
  bool reconnect = true;  ///< false: a hang-up / end of data ends run()
  /// Longest single read wait: stop requests are seen this fast. 100 ms = one VTIME, which lets the termios
  /// transport wait for each frame with a single blocking read() (transport.cpp).
  Nanoseconds poll_interval_ns = 100'000'000;
  /// 0 (default): wait for every frame (lowest latency, one wake-up per frame). > 0: periodic reads: the driver
  /// thread sleeps until its next wake-up (this period on average, each moved by up to +-25 %, io/read_schedule.hpp)
  /// and then reads everything that arrived: one wake-up per period, samples wait up to one period longer. While no
  /// data comes (a stall) it waits for the next byte as in the default mode. At most poll_interval_ns.
  Nanoseconds read_period_ns = 0;
  clock::ClockMapperConfig clock{};  ///< stream_rate_hz is filled from stream_rate_hz
  /// true: after SET_IMU_TRANSMIT_DATA the handshake reads the mask back (GET_IMU_TRANSMIT_DATA) and fails when the
  /// device does not stream every output asked for (a consumer that needs an output must not get zeros instead).
  bool verify_mask = false;
  /// Set: the handshake also writes the CAN output registers (an IG1-CAN configured over its serial port).
  std::optional<CanOutputSettings> can_output;
  /// The plausibility checks of data frames beyond the checksum (lpbus/plausibility.hpp: sensor id and timestamp
  /// continuous with the stream, float32 acc/gyro within 4x full scale). false only to measure without them
  /// (bench_false_frames --no-checks): a frame the checksum let through then becomes a sample.
  bool plausibility_checks = true;
};

enum class SessionState : std::uint8_t {
  kIdle,
  kConnecting,
  kConfiguring,
  kStreaming,
  kReconnecting,
  kStopped,
  kFailed
};
const char* to_string(SessionState s) noexcept;

/// The session's counters (meanings: kSessionCounters).
struct SessionCounters {
  lpbus::ParserStats parser{};
  std::uint64_t samples = 0;
  std::uint64_t other_frames = 0;
  std::uint64_t decode_errors = 0;
  std::uint64_t non_finite = 0;
  std::uint64_t implausible = 0;
  std::uint64_t gaps = 0;
  std::uint64_t samples_missing = 0;
  std::uint64_t sensor_resets = 0;
  std::uint64_t stalls = 0;
  std::uint64_t reconnects = 0;
  std::uint64_t hangups = 0;
  std::uint64_t open_failures = 0;
  std::uint64_t ack_timeouts = 0;
  std::uint64_t retries = 0;
  std::uint64_t nacks = 0;
  std::uint64_t ring_overflows = 0;
  std::uint64_t aux_overflows = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t io_errors = 0;
  std::uint64_t restarts = 0;
  std::uint64_t foreign_devices = 0;
};

/// The session's counter set (imurt/core/counters.hpp), in the order the reports list it.
inline constexpr auto kSessionCounters = join(
    std::to_array<Counter<SessionCounters>>({
        {&SessionCounters::samples, "samples", "samples", "samples handed to the sink (accepted or not)"},
    }),
    nested<&SessionCounters::parser>(),
    std::to_array<Counter<SessionCounters>>({
        {&SessionCounters::bytes_read, "bytes_read", "bytes", "bytes read from the transport"},
        {&SessionCounters::decode_errors, "decode_errors", "frames",
         "data frames whose payload size does not fit the configured format"},
        {&SessionCounters::non_finite, "non_finite", "frames",
         "data frames with NaN/inf values (bits the checksum let through): dropped", "non-finite frames"},
        {&SessionCounters::implausible, "implausible", "frames",
         "data frames the checksum let through but not a sample: sensor id or timestamp step inconsistent with the "
         "stream (not confirmed by the next frame), or float32 acc/gyro beyond 4x full scale: dropped",
         "implausible frames"},
        {&SessionCounters::other_frames, "other_frames", "frames", "non-data frames while streaming (late replies)"},
        {&SessionCounters::gaps, "gaps", "events", "gaps in the sensor time (samples flagged kFlagGapBefore)"},
        {&SessionCounters::samples_missing, "samples_missing", "samples", "samples missing in those gaps"},
        {&SessionCounters::sensor_resets, "sensor_resets", "events", "sensor restarts (kFlagSensorReset)"},
        {&SessionCounters::stalls, "stalls", "events", "data-idle periods longer than stall_timeout"},
        {&SessionCounters::hangups, "hangups", "events", "EOF / hang-up seen", "hang-ups"},
        {&SessionCounters::reconnects, "reconnects", "events",
         "successful re-handshakes after a hang-up or long stall"},
        {&SessionCounters::open_failures, "open_failures", "events", "reopen attempts that failed (port absent)"},
        {&SessionCounters::ack_timeouts, "ack_timeouts", "requests",
         "request timeouts (each one retried unless out of tries)"},
        {&SessionCounters::retries, "retries", "requests", "requests sent again"},
        {&SessionCounters::nacks, "nacks", "frames", "NACK replies"},
        {&SessionCounters::io_errors, "io_errors", "events", "reads/writes failing with kError"},
        {&SessionCounters::restarts, "restarts", "events",
         "device restarts while streaming (counter reset or format lost): configured again", "device restarts"},
        {&SessionCounters::foreign_devices, "foreign_devices", "events",
         "reconnects refused: another device (model/serial) answered on the port", "foreign devices"},
        {&SessionCounters::ring_overflows, "ring_overflows", "samples", "samples the sink refused (raw ring full)",
         "raw ring overflows"},
        {&SessionCounters::aux_overflows, "aux_overflows", "samples",
         "quaternion/magnetometer/temperature records the aux sink refused (aux ring full)", "aux ring overflows"},
    }));
constexpr const auto& counter_table(const SessionCounters*) noexcept {
  return kSessionCounters;
}

/// A snapshot of the session: its counters (consistent per field, not across fields) and its state.
struct SessionStats : SessionCounters {
  SessionState state = SessionState::kIdle;
};

/// The LPBUS device session: a SampleSource (imurt/core/source.hpp) over a byte transport.
class Session final : public SampleSource {
 public:
  /// transport must outlive the session. Samples go to the sink given to stream(SampleSink&, ...).
  Session(transport::Transport& transport, const SessionConfig& cfg);
  /// transport and sink must outlive the session: run(), stream(end) and poll() deliver to sink.
  Session(transport::Transport& transport, const SessionConfig& cfg, SampleSink& sink);

  /// Opens the transport and runs the handshake once (with per-request retries). Driver thread. The error names the
  /// port and what failed, e.g. "no LPBUS reply on /dev/ttyUSB0 at 921600 baud: wrong port or baud?"; an open failure
  /// is the transport's error as it is (transport::is_absent() tells a missing device from an unusable one).
  [[nodiscard]] Status connect() override;
  /// Reads and processes until deadline_ns or the first chunk; handles stalls. Returns false on hang-up/end of
  /// data (the transport is then closed). Driver thread; no allocation.
  bool poll(Nanoseconds deadline_ns) noexcept;
  /// connect() then stream until request_stop(), the optional end time (monotonic ns, 0: none) or a fatal error;
  /// reconnects with backoff as configured. A failure of the first connect is returned as an error.
  [[nodiscard]] Status run(Nanoseconds end_time_ns = 0);
  /// The streaming part of run(), after a successful connect() (so a caller can report the first connect's error
  /// before starting a driver thread). Reconnects retry every open failure, absent device or not (a device being
  /// plugged in may be refused until udev has set its permissions); fails only when give_up_after_ns runs out.
  [[nodiscard]] Status stream(Nanoseconds end_time_ns = 0);
  /// SampleSource: stream() into sink (which must outlive the session) from now on.
  [[nodiscard]] Status stream(SampleSink& sink, Nanoseconds end_time_ns) override;
  /// Any thread (async-signal-safe: one atomic store).
  void request_stop() noexcept override { stop_.store(true, std::memory_order_relaxed); }
  [[nodiscard]] bool stop_requested() const noexcept override { return stop_.load(std::memory_order_relaxed); }
  [[nodiscard]] const DeviceIdentity& identity() const noexcept override { return device_; }
  /// Before stream(): each data frame that carries one of lpbus::kAuxOutputs also gives an AuxSample (same
  /// sequence and sensor time as its ImuSample, handed over first). nullptr (default): none, and no cost.
  bool set_aux_sink(AuxSink* sink) noexcept override {
    aux_sink_ = sink;
    return true;
  }

  /// Any thread.
  [[nodiscard]] SessionStats stats() const noexcept;
  /// Driver thread (or after run() returned).
  [[nodiscard]] const DeviceIdentity& device() const noexcept { return device_; }
  [[nodiscard]] const lpbus::DataFormat& format() const noexcept { return cfg_.format; }
  [[nodiscard]] const SessionConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const clock::ClockMapper& clock() const noexcept { return clock_; }

  /// Called on the driver thread each time the device enters stream mode in the configured format (after every
  /// successful handshake, or at once when configure == false). The record command turns recording on here.
  std::function<void(const DeviceIdentity&, const lpbus::DataFormat&)> on_streaming;
  /// Called on the driver thread for every chunk read while streaming, after it was processed (may be empty).
  std::function<void(const transport::IoResult&)> on_chunk;

 private:
  enum class Reply : std::uint8_t { kAck, kNack, kValue, kTimeout, kHangup, kIoError };
  Reply request(lpbus::Command cmd, const std::uint32_t* value, std::uint8_t* reply, std::size_t& reply_len,
                const std::array<std::uint32_t, 16>* mapping = nullptr);
  Status handshake();
  Status configure_can_output(const std::string& where);
  void process(std::span<const std::uint8_t> bytes, Nanoseconds host_time_ns) noexcept;
  struct Decoded;
  void accept(const Decoded& d, std::size_t& n) noexcept;
  void end_of_stream() noexcept;
  void deliver_chunk(std::size_t n) noexcept;
  void publish() noexcept;
  void set_state(SessionState s) noexcept;
  bool reconnect_loop(Nanoseconds end_time_ns);
  bool wait_for_port(Nanoseconds ns) noexcept;
  bool device_restarted(std::uint64_t resets_before, std::uint64_t samples_before, std::uint64_t unfit_before) noexcept;
  bool reconfigure();
  void started_streaming();

  transport::Transport& transport_;
  SessionConfig cfg_;
  SampleSink* sink_;
  AuxSink* aux_sink_ = nullptr;
  lpbus::Parser parser_;
  lpbus::TickUnwrapper unwrap_;  // the wire's 32-bit counts of 2 ms -> monotonic ticks for the clock mapper
  lpbus::StreamCheck check_;     // sensor id and timestamp continuity (plausibility.hpp); sees every decoded frame
  clock::ClockMapper clock_;
  DeviceIdentity device_;
  std::atomic<bool> stop_{false};
  std::uint32_t sequence_ = 0;
  bool first_sample_ = true;
  Nanoseconds last_data_mono_ = 0;
  bool in_stall_ = false;
  std::uint64_t samples_at_connect_ = 0;  // local_.samples when the last handshake ended
  std::uint64_t unfit_in_row_ = 0;        // data frames in a row that did not fit the format
  bool restart_pending_ = false;          // poll() saw the device restart: stream() configures it again
  bool reset_candidate_ = false;          // a counter reset waiting for restart_confirm_frames samples to confirm it
  std::uint64_t since_reset_ = 0;         // samples since that reset
  DeviceIdentity first_device_;           // the first connect's device (require_same_device)
  bool have_first_device_ = false;
  ReadSchedule schedule_;
  bool read_full_ = false;  // the last read filled rx_: more is waiting, read again before sleeping
  std::array<std::uint8_t, 4096> rx_{};
  // The data frames of one chunk, decoded, before they are mapped: every frame of a chunk has the chunk's receipt
  // time, and the later frames bound when the earlier ones can have arrived (deliver_chunk()).
  struct PendingSample {
    ImuSample sample;
    AuxSample aux;  // the frame's quaternion / magnetometer / temperature, when with_aux
    std::int64_t ticks = 0;
    bool reset = false;
    bool with_aux = false;  // an aux sink is set and the frame carries those outputs
  };
  // A decoded frame before the unwrapper: the one StreamCheck holds until the next frame decides (its host time is
  // its own chunk's receipt).
  struct Decoded {
    ImuSample sample;
    AuxSample aux;
    bool with_aux = false;
  };
  Decoded held_{};
  static constexpr std::size_t kMaxChunkSamples = 4096 / lpbus::frame_size(4) + 2;
  std::array<PendingSample, kMaxChunkSamples> pending_{};
  SessionCounters local_{};  // driver thread's own counters (parser stats copied in publish())
  PublishedCounters<SessionCounters> pub_;
  std::atomic<std::uint8_t> state_{0};
};

}  // namespace imurt::session
