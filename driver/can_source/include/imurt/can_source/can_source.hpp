// The CAN source: a SampleSource (imurt/core/source.hpp) over a frame link, as session::Session is over a byte
// transport. connect() opens the link; stream() reads frames in batches, feeds can::Decoder (cycle assembly, the
// index x period clock model through clock::ClockMapper) and hands every sample to the sink. A live link that goes
// down (interface down, removed) is closed and reopened with backoff, like the serial unplug path; the decoder
// then restarts its cycle assembly, and the sample index continues from the receive times (the outage is a gap).
// A replay ends at the end of its log. Configuration stays on the serial port: the source only listens.
// Thread context: connect()/stream() on the driver thread; stats() and request_stop() from any thread. After
// connect(), no allocation, lock, exception or log per frame.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "imurt/can/can.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/core/counters.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/core/identity.hpp"
#include "imurt/core/source.hpp"
#include "imurt/core/types.hpp"

namespace imurt::can_source {

struct CanSourceConfig {
  can::CanConfig can{};
  bool reconnect = true;                        ///< false: a link that goes down ends stream()
  Nanoseconds stall_timeout_ns = 250'000'000;   ///< no sample for this long: one stall counted
  Nanoseconds backoff_initial_ns = 50'000'000;  ///< first wait before reopening
  Nanoseconds backoff_max_ns = 1'000'000'000;   ///< backoff doubles up to this
  Nanoseconds give_up_after_ns = 0;             ///< stop reconnecting after this long down; 0: never
  Nanoseconds poll_interval_ns = 100'000'000;   ///< longest single read wait (stop requests are seen this fast)
};

/// The source's own counters; the decoder's are nested (meanings: kCanSourceCounters).
struct CanSourceCounters {
  can::DecoderCounters decoder{};
  std::uint64_t reads = 0;
  std::uint64_t link_downs = 0;
  std::uint64_t reconnects = 0;
  std::uint64_t open_failures = 0;
  std::uint64_t io_errors = 0;
  std::uint64_t stalls = 0;
  std::uint64_t ring_overflows = 0;
};

inline constexpr auto kCanSourceCounters =
    join(nested<&CanSourceCounters::decoder>(),
         std::to_array<Counter<CanSourceCounters>>({
             {&CanSourceCounters::reads, "reads", "calls", "link reads that returned frames"},
             {&CanSourceCounters::link_downs, "link_downs", "events", "interface down or removed (or end of the log)"},
             {&CanSourceCounters::reconnects, "reconnects", "events", "successful reopens after the link went down"},
             {&CanSourceCounters::open_failures, "open_failures", "events", "reopen attempts that failed"},
             {&CanSourceCounters::io_errors, "io_errors", "events", "reads failing with an error other than down"},
             {&CanSourceCounters::stalls, "stalls", "events", "no sample for longer than stall_timeout"},
             {&CanSourceCounters::ring_overflows, "ring_overflows", "samples",
              "samples the sink refused (raw ring full)", "raw ring overflows"},
         }));
constexpr const auto& counter_table(const CanSourceCounters*) noexcept {
  return kCanSourceCounters;
}

class CanSource final : public SampleSource {
 public:
  /// cfg.can must pass can::validate(); link must outlive the source.
  CanSource(FrameLink& link, const CanSourceConfig& cfg);

  /// Opens the link. The error is the link's ("can0: no such CAN interface: No such device").
  [[nodiscard]] Status connect() override;
  [[nodiscard]] Status stream(SampleSink& sink, Nanoseconds end_time_ns) override;
  void request_stop() noexcept override { stop_.store(true, std::memory_order_relaxed); }
  [[nodiscard]] bool stop_requested() const noexcept override { return stop_.load(std::memory_order_relaxed); }
  [[nodiscard]] const DeviceIdentity& identity() const noexcept override { return identity_; }

  /// Any thread: a snapshot of the counters.
  [[nodiscard]] CanSourceCounters stats() const noexcept { return pub_.snapshot(); }
  /// Driver thread (or after stream() returned).
  [[nodiscard]] const can::Decoder& decoder() const noexcept { return decoder_; }
  [[nodiscard]] const CanSourceConfig& config() const noexcept { return cfg_; }

 private:
  bool reopen(Nanoseconds end_time_ns);
  void publish() noexcept;

  FrameLink& link_;
  CanSourceConfig cfg_;
  can::Decoder decoder_;
  DeviceIdentity identity_;
  std::atomic<bool> stop_{false};
  std::array<can::Frame, 64> batch_{};
  CanSourceCounters local_{};
  PublishedCounters<CanSourceCounters> pub_;
};

}  // namespace imurt::can_source
