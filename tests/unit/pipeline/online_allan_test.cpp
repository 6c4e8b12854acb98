// OnlineAllanThread: a producer thread pushes ImuSamples into an imurt::ring::SpscRing while the Allan thread consumes
// them; snapshots are taken mid-run; the final sums equal a batch accumulator fed the same values; no allocation after
// start() (the shared counter, tests/support/alloc_counter.hpp, defined in this file, armed on all threads: the Allan
// thread has no start hook).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include "alloc_counter.hpp"
#include "imurt/pipeline/online_allan.hpp"
#include "noise_gen.hpp"

namespace imurt::pipeline {
namespace {

namespace alloc = imurt::test::alloc;

// Positive control: counting on all threads sees an allocation made on another thread, and nothing once disarmed.
TEST(OnlineAllan, AllocationCounterSeesOtherThreads) {
  ASSERT_TRUE(alloc::hooks_installed()) << "sanitizer malloc hooks could not be installed";
  const alloc::Counts before = alloc::snapshot();
  void* volatile sink = nullptr;
  std::atomic<int> step{0};
  std::thread t([&] {  // created before counting starts: only what it does while counted is seen
    while (step.load() != 1) std::this_thread::yield();
    auto* v = new std::vector<double>(64);
    sink = v;
    delete v;
    step.store(2);
  });
  {
    const alloc::CountOnAllThreads counting;
    step.store(1);
    while (step.load() != 2) std::this_thread::yield();
  }
  t.join();
  const alloc::Counts counted = alloc::snapshot() - before;
  EXPECT_GE(counted.allocs, 2u);
  EXPECT_GE(counted.frees, 2u);
  std::thread quiet([&sink] {
    sink = std::malloc(8);
    std::free(sink);
  });
  quiet.join();
  EXPECT_EQ(alloc::snapshot().allocs, before.allocs + counted.allocs);
}

ImuSample make_sample(const allan::AxisArray& y, std::uint64_t i, double rate) {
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
  allan::test::NoiseGen gen(3, 1 / rate, allan::test::ig1_truth());
  std::vector<ImuSample> samples(n);
  allan::AllanAccumulator batch;
  for (std::uint64_t i = 0; i < n; ++i) {
    samples[i] = make_sample(gen.next(), i, rate);
    allan::AxisArray y{};
    for (int k = 0; k < 3; ++k) {
      y[k] = samples[i].gyr[k];
      y[3 + k] = samples[i].acc[k];
    }
    batch.add(y);
  }
  imurt::ring::SpscRing<ImuSample> ring(1024);
  imurt::ring::Doorbell bell;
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
  const alloc::Counts before = alloc::snapshot();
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
  {
    const alloc::CountOnAllThreads counting;  // this thread only pushes and rings: what is counted is the Allan thread
    produce_until(n / 2);
  }
  const alloc::Counts during = alloc::snapshot() - before;
  EXPECT_EQ(during.allocs, 0u) << "the consumer thread allocated while running";
  EXPECT_EQ(during.frees, 0u) << "the consumer thread freed while running";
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
      const allan::AllanResult r = online.estimate();
      ASSERT_GT(r.curve.points.size(), 10u);
      EXPECT_NEAR(r.dt, 1 / rate, 1e-9);
      EXPECT_NEAR(r.fits[0].p[allan::kTermN].value / 2.35e-4, 1.0, 0.1);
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
  allan::AllanSums b;
  batch.copy_sums(b);
  const OnlineSnapshot fin = online.snapshot();
  ASSERT_EQ(fin.sums.samples, n);
  ASSERT_EQ(fin.sums.taus.size(), b.taus.size());
  for (std::size_t i = 0; i < b.taus.size(); ++i) {
    EXPECT_EQ(fin.sums.taus[i].terms, b.taus[i].terms);
    for (int a = 0; a < allan::kAxes; ++a) EXPECT_EQ(fin.sums.taus[i].sum[a], b.taus[i].sum[a]);
  }
  EXPECT_TRUE(fin.has_gyr);
  EXPECT_TRUE(fin.has_acc);
  const allan::AllanResult r = online.estimate();
  EXPECT_NEAR(r.fits[3].p[allan::kTermN].value / 9.1e-3, 1.0, 0.05);
}

TEST(OnlineAllan, StopWithoutDataAndRestart) {
  imurt::ring::SpscRing<ImuSample> ring(16);
  imurt::ring::Doorbell bell;
  OnlineAllanThread online(ring, bell);
  online.start();
  online.stop();
  EXPECT_EQ(online.consumed(), 0u);
  const allan::AllanResult r = online.estimate(100.0);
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
}  // namespace imurt::pipeline
