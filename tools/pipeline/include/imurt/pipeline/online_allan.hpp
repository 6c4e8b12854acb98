// Online Allan statistics while the driver runs: a background thread drains an ring::SpscRing<ImuSample> (it is that
// ring's ONE consumer) into an AllanAccumulator (gyro x,y,z, acc x,y,z; float SI values as the ring carries them).
//
// Usage (as in `imurt stream --allan`):
//   imurt::ring::SpscRing<imurt::ImuSample> ring(4096);  imurt::ring::Doorbell bell;  // producer: push, bell.ring()
//   imurt::pipeline::OnlineAllanThread allan(ring, bell);                      // allocates everything here
//   allan.start();
//   ... every few seconds, from any non-real-time thread:
//   imurt::allan::AllanResult r = allan.estimate();                        // curve + N, K, B fits (allocates)
//   std::fputs(imurt::allan::summary_text(r).c_str(), stderr);
//   allan.stop();                                                          // joins; also in the destructor
//
// Thread context: start/stop from one control thread; snapshot()/estimate()/counters from any thread.
// Consumer thread: amortised O(1) per sample, no allocation after start(); every publish_every samples it copies the
// sums into a pre-sized snapshot buffer under a mutex taken with try_lock (never waits: if a reader holds it, the
// copy is retried on the next sample). Readers lock that mutex only to copy the buffer: the real-time producer never
// touches it. Samples without a triad (flags) hold that triad's previous value; dt comes from sensor_time_ns.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <thread>

#include "imurt/allan/accumulator.hpp"
#include "imurt/allan/analysis.hpp"
#include "imurt/core/counters.hpp"
#include "imurt/core/types.hpp"
#include "imurt/ring/doorbell.hpp"
#include "imurt/ring/spsc_ring.hpp"

namespace imurt::pipeline {

struct OnlineConfig {
  allan::GridConfig grid;
  allan::AnalysisConfig analysis;          ///< used by estimate()
  std::uint32_t publish_every = 256;       ///< samples between snapshot copies (~0.25 s at 1 kHz)
  std::int64_t idle_wait_ns = 50'000'000;  ///< doorbell wait when the ring is empty (bounds stop() latency)
};

/// The consumer thread's counters (meanings: kOnlineAllanCounters).
struct OnlineAllanCounters {
  std::uint64_t consumed = 0;
  std::uint64_t publications = 0;
  std::uint64_t gaps = 0;
};

/// The online Allan thread's counter set (imurt/core/counters.hpp).
inline constexpr auto kOnlineAllanCounters = std::to_array<Counter<OnlineAllanCounters>>({
    {&OnlineAllanCounters::consumed, "consumed", "samples", "samples drained from the ring into the accumulator"},
    {&OnlineAllanCounters::publications, "publications", "events", "snapshot copies made for readers"},
    {&OnlineAllanCounters::gaps, "gaps", "samples", "samples flagged kFlagGapBefore / kFlagSensorReset"},
});
constexpr const auto& counter_table(const OnlineAllanCounters*) noexcept {
  return kOnlineAllanCounters;
}

/// A consistent copy of the online state.
struct OnlineSnapshot {
  allan::AllanSums sums;
  double dt = 0;           ///< s, from sensor_time_ns of the first and last consumed samples (0 if < 2)
  std::uint64_t gaps = 0;  ///< samples flagged kFlagGapBefore / kFlagSensorReset
  bool has_gyr = false, has_acc = false;
};

class OnlineAllanThread {
 public:
  OnlineAllanThread(ring::SpscRing<ImuSample>& in, ring::Doorbell& bell, const OnlineConfig& cfg = {});
  ~OnlineAllanThread();
  OnlineAllanThread(const OnlineAllanThread&) = delete;
  OnlineAllanThread& operator=(const OnlineAllanThread&) = delete;

  /// Starts the consumer thread (no-op if running). Throws std::system_error if the thread cannot start.
  void start();
  /// Drains what is in the ring, publishes a final snapshot and joins (no-op if not running).
  void stop();
  [[nodiscard]] bool running() const noexcept { return running_.load(std::memory_order_acquire); }

  /// Latest published state (any thread; allocates the copy).
  [[nodiscard]] OnlineSnapshot snapshot() const;
  /// Curve and fits from the latest snapshot (any thread; allocates; dt fallback 1/rate when timestamps are absent).
  [[nodiscard]] allan::AllanResult estimate(double fallback_rate_hz = 0) const;
  /// The consumer thread's counters (any thread).
  [[nodiscard]] OnlineAllanCounters counters() const noexcept { return counters_.snapshot(); }
  /// Samples consumed so far (any thread).
  [[nodiscard]] std::uint64_t consumed() const noexcept { return counters_.get<&OnlineAllanCounters::consumed>(); }
  /// Snapshot copies made so far (any thread).
  [[nodiscard]] std::uint64_t publications() const noexcept {
    return counters_.get<&OnlineAllanCounters::publications>();
  }

 private:
  void run();
  void consume(const ImuSample& s) noexcept;
  void try_publish(bool force);

  ring::SpscRing<ImuSample>& in_;
  ring::Doorbell& bell_;
  OnlineConfig cfg_;
  allan::AllanAccumulator acc_;  // consumer thread only
  allan::AxisArray y_{};
  Nanoseconds t_first_ = 0, t_last_ = 0;
  std::uint64_t since_publish_ = 0;
  bool has_gyr_ = false, has_acc_ = false, pending_ = false;

  mutable std::mutex snap_mutex_;
  OnlineSnapshot snap_;  // guarded by snap_mutex_
  std::atomic<bool> stop_{false}, running_{false};
  PublishedCounters<OnlineAllanCounters> counters_;  // written by the consumer thread only
  std::thread thread_;
};

}  // namespace imurt::pipeline
