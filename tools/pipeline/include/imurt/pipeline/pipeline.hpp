// The driver pipeline (docs/driver.md, "Pipeline"), two ways (PipelineConfig::corrector_thread):
// kRt (default), two threads:
//   driver thread: Session (transport -> parser -> ImuSample with mapped time) -> try_push into the raw ring::SpscRing
//                  (never blocks; overflow counted) -> ring the ring::Doorbell
//   RT thread:     RtLoop pops, applies the corrector (a = T K (raw - b), float or fixed point), pushes to the output
//                  ring
//   caller:        pops corrected samples from output() (wait on output_bell()).
// kDriver, one thread: the driver thread itself is the real-time thread (SCHED_FIFO, pinning as cfg.rt asks) and
//   applies the corrector to each sample right after parsing it (RtLoop::process_inline: the same stage, hot swap,
//   fan-out and counters), then pushes to the output ring. One wake-up per sample instead of two: the lowest CPU
//   use and latency; the price is that the corrector shares its thread with the transport and the session logic
//   (reconnects, clock mapping), which never allocate or lock per sample either (docs/realtime.md).
// Replays use InlinePipeline: the same session, parser and corrector on the caller's thread, lossless and
// deterministic (no ring can overflow), so a capture always decodes to the same samples.
// Thread context: construct, start(), stop(), run_inline() on one control thread; stats() from any thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "imurt/corrector/corrector_stage.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/session/session.hpp"
#include "imurt/transport/transport.hpp"
#include "imurt/ring/doorbell.hpp"
#include "imurt/ring/spsc_ring.hpp"
#include "imurt/rt/rt_loop.hpp"

namespace imurt::pipeline {

/// Where the corrector runs (see the top of this file).
enum class CorrectorThread {
  kRt,      ///< on its own real-time thread (RtLoop) behind the raw ring
  kDriver,  ///< on the driver thread, right after each frame is parsed (one thread)
};

struct PipelineConfig {
  session::SessionConfig session{};
  corrector::ImuCalibration calibration{};                            ///< identity by default
  corrector::CorrectorKind corrector = corrector::CorrectorKind::kFloat;  ///< kFixed: fixed point on the 16-bit counts
  std::size_t raw_capacity = 4096;                                ///< raw ring slots (10 s at 400 Hz)
  std::size_t output_capacity = 8192;                             ///< output ring slots
  rt::RtLoopConfig rt{};  ///< priority 0 = normal scheduling; set e.g. 80 for SCHED_FIFO
  /// kDriver: rt.priority, rt.realtime and the hooks apply to the driver thread; it is pinned to driver_cpu, or to
  /// rt.cpu when driver_cpu is -1. rt.idle_timeout and rt.max_batch are not used.
  CorrectorThread corrector_thread = CorrectorThread::kRt;
  /// CPU to pin the driver thread to (-1: no pinning). With rt.cpu set to the same CPU, every hand-over between
  /// the driver and the RT thread is a local wake-up (no inter-processor interrupt): the cheapest set-up on a
  /// machine that reserves one core for the IMU (docs/realtime.md).
  int driver_cpu = -1;
};

/// CPU time consumed so far by the pipeline's own threads, ns (-1: not running).
struct ThreadCpu {
  std::int64_t driver_ns = -1;  ///< driver thread: transport reads, parsing, clock mapping, raw ring pushes
  std::int64_t rt_ns = -1;      ///< real-time thread: ring pops, corrector, output pushes, ring::Doorbell waits (0 with
                                ///< CorrectorThread::kDriver: the corrector's time is in driver_ns)
};

struct PipelineStats {
  session::SessionStats session{};
  rt::RtLoopStats rt{};
  std::uint64_t raw_dropped = 0;     ///< samples the raw ring refused (RT loop too slow)
  std::uint64_t output_dropped = 0;  ///< corrected samples the output ring refused (consumer too slow)
};

/// The corrector stage for a configuration: its kind, its calibration, and the wire scales of its format.
corrector::CorrectorStage make_stage(const PipelineConfig& cfg, const corrector::ImuCalibration& cal) noexcept;
/// The 16-bit wire scales of a session's data format and gyro source (for the fixed-point corrector).
corrector::WireScales wire_scales(const session::SessionConfig& session) noexcept;

class Pipeline final : private session::SampleSink {
 public:
  /// transport must outlive the pipeline.
  Pipeline(transport::Transport& transport, const PipelineConfig& cfg);
  ~Pipeline() override;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Connects (handshake on the calling thread, so its error comes back here), starts the RT loop and the driver
  /// thread, which streams until stop() / end_time_ns (monotonic, 0: none) / a fatal error. realtime_warning() tells
  /// what enter_realtime() could not get.
  session::SessionResult start(Nanoseconds end_time_ns = 0);
  /// Stops the driver thread, then the RT loop (which drains the raw ring first). Idempotent.
  void stop();
  /// The driver thread has ended (end time, end of data, or gave up); error() tells why if it failed.
  [[nodiscard]] bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
  [[nodiscard]] std::string error() const;

  /// Consumer side: corrected samples. One consumer thread.
  ring::SpscRing<ImuSample>& output() noexcept { return output_; }
  ring::Doorbell& output_bell() noexcept { return output_bell_; }

  /// Any thread.
  [[nodiscard]] PipelineStats stats() const noexcept;
  [[nodiscard]] const std::string& realtime_warning() const noexcept { return rt_warning_; }
  /// CPU time of the driver and RT threads so far (per-thread CPU clocks). Control thread, while running.
  [[nodiscard]] ThreadCpu thread_cpu() noexcept;
  [[nodiscard]] const session::Session& session() const noexcept { return session_; }
  session::Session& session() noexcept { return session_; }
  /// Replace the calibration while running (validated by the caller); lock-free for the RT thread.
  void publish_calibration(const corrector::ImuCalibration& cal) { loop_.publish_stage(make_stage(cfg_, cal)); }

 private:
  bool on_sample(const ImuSample& s) noexcept override;  // driver thread: into the raw ring

  PipelineConfig cfg_;
  ring::SpscRing<ImuSample> raw_;
  ring::Doorbell raw_bell_;
  ring::SpscRing<ImuSample> output_;
  ring::Doorbell output_bell_;
  session::Session session_;
  rt::RtLoop<corrector::CorrectorStage> loop_;
  std::thread driver_;
  std::promise<rt::RealtimeStatus> driver_setup_;  // the driver thread's real-time set-up, for start()
  std::atomic<bool> finished_{false};
  std::string rt_warning_;
  std::string error_;  // written by the driver thread before finished_ is set
  bool started_ = false;
};

// ---- inline mode ------------------------------------------------------------------------------------------------

/// Replays and tests: the same session, parser and corrector on the caller's thread; every corrected sample goes to
/// the consumer callback at once. Lossless and deterministic (no ring to overflow). Single thread, except
/// request_stop() (any thread, async-signal-safe).
class InlinePipeline final : private session::SampleSink {
 public:
  InlinePipeline(transport::Transport& transport, const PipelineConfig& cfg, std::function<void(const ImuSample&)> consumer);
  /// connect() (no handshake when cfg.session.configure is false) and stream until end of data / stop / end time.
  session::SessionResult run(Nanoseconds end_time_ns = 0) { return session_.run(end_time_ns); }
  void request_stop() noexcept { session_.request_stop(); }
  [[nodiscard]] const session::Session& session() const noexcept { return session_; }
  session::Session& session() noexcept { return session_; }

 private:
  bool on_sample(const ImuSample& raw) noexcept override;
  corrector::CorrectorStage corrector_;
  std::function<void(const ImuSample&)> consumer_;
  session::Session session_;
};

/// CSV output of corrected samples in the EuRoC IMU layout, SI units. timestamp = sample's sensor_time_ns (the
/// sensor clock mapped onto CLOCK_MONOTONIC).
inline constexpr const char* kEurocCsvHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
    "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
/// Formats one line (with '\n') into buf; returns its length. No allocation. %.9g keeps every float bit.
std::size_t format_euroc_line(const ImuSample& s, char* buf, std::size_t size) noexcept;

}  // namespace imurt::pipeline
