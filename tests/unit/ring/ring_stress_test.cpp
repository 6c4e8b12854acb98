// Two-thread stress of SpscRing and Doorbell (run under TSan: label 'threaded').
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "imurt/core/types.hpp"
#include "imurt/ring/spsc_ring.hpp"

using imurt::ImuSample;
using imurt::ring::Doorbell;
using imurt::ring::SpscRing;

namespace {

#if defined(__SANITIZE_THREAD__)
constexpr std::uint32_t kItems = 400'000;  // TSan is ~10x slower: fewer items, same interleavings per item
#elif defined(__SANITIZE_ADDRESS__)
constexpr std::uint32_t kItems = 1'000'000;
#else
constexpr std::uint32_t kItems = 4'000'000;
#endif

// Every field derived from the sequence number, so a torn or stale slot read is detected.
ImuSample make(std::uint32_t i) {
  ImuSample s;
  s.sequence = i;
  s.host_time_ns = static_cast<imurt::Nanoseconds>(i) * 3 + 1;
  s.sensor_time_ns = -static_cast<imurt::Nanoseconds>(i);
  s.flags = i ^ 0xA5A5A5A5u;
  s.sensor_ticks = i * 7u;
  s.acc = {float(i & 0xFFFF), float(i >> 16), 1.0f};
  s.gyr = {-float(i & 0xFFFF), 2.0f, float(i >> 16)};
  s.acc_counts = {std::int16_t(i & 0x7FFF), 1, 2};
  s.gyr_counts = {3, std::int16_t((i >> 3) & 0x7FFF), 4};
  return s;
}

bool intact(const ImuSample& s) {
  const ImuSample e = make(s.sequence);
  return s.host_time_ns == e.host_time_ns && s.sensor_time_ns == e.sensor_time_ns && s.flags == e.flags &&
         s.sensor_ticks == e.sensor_ticks && s.acc == e.acc && s.gyr == e.gyr && s.acc_counts == e.acc_counts &&
         s.gyr_counts == e.gyr_counts;
}

}  // namespace

// Producer retries when full (no loss): every item arrives once, in order, intact; the ring counts exactly the
// failed attempts as drops.
TEST(SpscRingStress, NoLossInOrderWhenProducerRetries) {
  SpscRing<ImuSample> ring(256);
  std::uint64_t failed_attempts = 0;
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kItems; ++i) {
      const ImuSample s = make(i);
      while (!ring.try_push(s)) {
        ++failed_attempts;
        std::this_thread::yield();
      }
    }
  });
  std::uint32_t expected = 0;
  std::uint64_t bad = 0;
  while (expected < kItems) {
    ImuSample s;
    if (!ring.try_pop(s)) {
      std::this_thread::yield();
      continue;
    }
    if (s.sequence != expected || !intact(s)) ++bad;
    expected = s.sequence + 1;
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(expected, kItems);
  EXPECT_EQ(ring.pushed(), kItems);
  EXPECT_EQ(ring.popped(), kItems);
  EXPECT_EQ(ring.dropped(), failed_attempts);
  ImuSample s;
  EXPECT_FALSE(ring.try_pop(s));
}

// Producer never retries and the consumer is slowed down: the ring overflows. Exactly the items whose push
// succeeded arrive, in order, and dropped() equals the failed pushes.
TEST(SpscRingStress, ExactDropAccountingWhenOverflowing) {
  SpscRing<ImuSample> ring(64);
  const std::uint32_t n = kItems / 4;
  std::vector<std::uint8_t> accepted(n, 0);
  std::atomic<bool> done{false};
  std::uint64_t failures = 0;
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < n; ++i) {
      if (ring.try_push(make(i))) {
        accepted[i] = 1;
      } else {
        ++failures;
      }
    }
    done.store(true, std::memory_order_release);
  });
  std::vector<std::uint32_t> received;
  received.reserve(n);
  std::uint64_t bad = 0, spins = 0;
  std::atomic<std::uint64_t> sink{0};
  for (;;) {
    ImuSample s;
    if (ring.try_pop(s)) {
      if (!intact(s)) ++bad;
      received.push_back(s.sequence);
      // Slow consumer: busy work every item keeps the ring full most of the time.
      std::uint64_t acc = s.sequence;
      for (int k = 0; k < 50; ++k) acc = acc * 6364136223846793005ull + 1442695040888963407ull;
      sink.store(acc, std::memory_order_relaxed);
      continue;
    }
    if (done.load(std::memory_order_acquire) && ring.empty()) break;
    ++spins;
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_GT(failures, 0u) << "the test must actually overflow the ring";
  EXPECT_EQ(ring.dropped(), failures);
  EXPECT_EQ(ring.pushed() + ring.dropped(), n);
  EXPECT_EQ(received.size(), ring.pushed());
  // Received == accepted, in increasing order.
  std::size_t k = 0;
  std::uint64_t mismatches = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!accepted[i]) continue;
    if (k >= received.size() || received[k] != i) ++mismatches;
    ++k;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(k, received.size());
}

// Consumer sleeps on the Doorbell; the producer pushes bursts with pauses. No wake-up may be lost: a wait that
// times out while the producer is still running means a lost ring().
TEST(SpscRingStress, DoorbellNeverLosesAWakeup) {
  SpscRing<ImuSample> ring(1024);
  Doorbell bell;
#if defined(__SANITIZE_THREAD__)
  const std::uint32_t n = 20'000;
#else
  const std::uint32_t n = 200'000;
#endif
  std::atomic<bool> producer_done{false};
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < n; ++i) {
      while (!ring.try_push(make(i))) std::this_thread::yield();
      bell.ring();
      if (i % 512 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));  // let the consumer sleep
    }
    producer_done.store(true, std::memory_order_release);
  });
  std::uint32_t expected = 0;
  std::uint64_t bad = 0, timeouts_while_running = 0;
  while (expected < n) {
    ImuSample s;
    const auto seen = bell.epoch();
    if (ring.try_pop(s)) {
      if (s.sequence != expected || !intact(s)) ++bad;
      expected = s.sequence + 1;
      continue;
    }
    if (!bell.wait_for(seen, std::chrono::seconds(5)) && !producer_done.load(std::memory_order_acquire)) {
      ++timeouts_while_running;
    }
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(timeouts_while_running, 0u);
  EXPECT_GT(bell.sleeps(), 0u) << "the consumer should have slept at least once";
}
