// OnlineAllanThread: a producer thread pushes ImuSamples into an SpscRing while the Allan thread consumes them;
// snapshots are taken mid-run; the final sums equal a batch accumulator fed the same values; no allocation after
// start() (global operator new counted).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "imurt/allan/online.hpp"
#include "noise_gen.hpp"

// The replacement operators below pair malloc/free by design; GCC cannot see that through inlining.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<std::uint64_t> g_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t al) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace imurt::allan {
namespace {

ImuSample make_sample(const AxisArray& y, std::uint64_t i, double rate) {
  ImuSample s;
  s.sequence = static_cast<std::uint32_t>(i);
  s.flags = kFlagAcc | kFlagGyr;
  s.sensor_time_ns = static_cast<Nanoseconds>(static_cast<double>(i) * 1e9 / rate);
  s.host_time_ns = s.sensor_time_ns;
  for (int k = 0; k < 3; ++k) {
    s.gyr[k] = static_cast<float>(y[k]);
    s.acc[k] = static_cast<float>(y[3 + k]);
  }
  return s;
}

TEST(OnlineAllan, LiveSnapshotsMatchBatchAndNoAllocationAfterStart) {
  const double rate = 400;
  const std::uint64_t n = 120'000;  // 300 s at 400 Hz
  // Pre-generate (allocations happen here, before the counted window).
  test::NoiseGen gen(3, 1 / rate, test::ig1_truth());
  std::vector<ImuSample> samples(n);
  AllanAccumulator batch;
  for (std::uint64_t i = 0; i < n; ++i) {
    samples[i] = make_sample(gen.next(), i, rate);
    AxisArray y{};
    for (int k = 0; k < 3; ++k) {
      y[k] = samples[i].gyr[k];
      y[3 + k] = samples[i].acc[k];
    }
    batch.add(y);
  }
  SpscRing<ImuSample> ring(1024);
  Doorbell bell;
  OnlineConfig cfg;
  cfg.publish_every = 400;
  OnlineAllanThread online(ring, bell, cfg);
  online.start();
  EXPECT_TRUE(online.running());
  // Let the thread reach its loop, then count allocations while half the data flows through.
  while (online.publications() == 0 && online.consumed() == 0) {
    ASSERT_TRUE(ring.try_push(samples[0]));
    bell.ring();
    while (online.consumed() == 0) std::this_thread::yield();
  }
  const std::uint64_t allocs_before = g_allocs.load();
  std::uint64_t next = 1;
  auto produce_until = [&](std::uint64_t end) {
    while (next < end) {
      if (ring.try_push(samples[next])) {
        ++next;
        bell.ring();
      } else {
        std::this_thread::yield();
      }
    }
    while (online.consumed() < end) std::this_thread::yield();
  };
  produce_until(n / 2);
  const std::uint64_t allocs_during = g_allocs.load() - allocs_before;
  EXPECT_EQ(allocs_during, 0u) << "the consumer thread allocated while running";
  EXPECT_GT(online.publications(), 10u);

  // Live estimate mid-run (reader side allocates, acquisition continues in a second producer thread).
  std::atomic<bool> done{false};
  std::thread producer([&] {
    produce_until(n);
    done.store(true);
  });
  int live = 0;
  std::uint64_t last_samples = 0;
  while (!done.load()) {
    const OnlineSnapshot snap = online.snapshot();
    EXPECT_GE(snap.sums.samples, last_samples);
    last_samples = snap.sums.samples;
    if (live < 3 && snap.sums.samples > 20'000) {
      const AllanResult r = online.estimate();
      ASSERT_GT(r.curve.points.size(), 10u);
      EXPECT_NEAR(r.dt, 1 / rate, 1e-9);
      EXPECT_NEAR(r.fits[0].p[kTermN].value / 2.35e-4, 1.0, 0.1);
      ++live;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  producer.join();
  online.stop();
  EXPECT_FALSE(online.running());
  // (ring.dropped() counts the producer's retries on a full ring here: every sample was eventually pushed.)
  EXPECT_EQ(online.consumed(), n);

  // Final snapshot: identical sums to the batch accumulator on the same (float) values.
  AllanSums b;
  batch.copy_sums(b);
  const OnlineSnapshot fin = online.snapshot();
  ASSERT_EQ(fin.sums.samples, n);
  ASSERT_EQ(fin.sums.taus.size(), b.taus.size());
  for (std::size_t i = 0; i < b.taus.size(); ++i) {
    EXPECT_EQ(fin.sums.taus[i].terms, b.taus[i].terms);
    for (int a = 0; a < kAxes; ++a) EXPECT_EQ(fin.sums.taus[i].sum[a], b.taus[i].sum[a]);
  }
  EXPECT_TRUE(fin.has_gyr);
  EXPECT_TRUE(fin.has_acc);
  const AllanResult r = online.estimate();
  EXPECT_NEAR(r.fits[3].p[kTermN].value / 9.1e-3, 1.0, 0.05);
}

TEST(OnlineAllan, StopWithoutDataAndRestart) {
  SpscRing<ImuSample> ring(16);
  Doorbell bell;
  OnlineAllanThread online(ring, bell);
  online.start();
  online.stop();
  EXPECT_EQ(online.consumed(), 0u);
  const AllanResult r = online.estimate(100.0);
  EXPECT_TRUE(r.curve.points.empty());  // nothing to estimate yet, and no crash
  online.start();
  ImuSample s;
  s.flags = kFlagGyr;
  ASSERT_TRUE(ring.try_push(s));
  bell.ring();
  online.stop();  // drains before joining
  EXPECT_EQ(online.consumed(), 1u);
}

}  // namespace
}  // namespace imurt::allan
