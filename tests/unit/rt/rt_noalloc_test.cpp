// Proves that RtLoop performs no heap allocation (and no free) on its thread after start-up.
//
// How: the shared counter (tests/support/alloc_counter.hpp, defined in this file) counts every operator new/delete
// and malloc-family call of a thread while it is armed. The RT thread arms itself in the RtLoop's on_loop_enter hook
// (called after all set-up) and disarms in on_loop_exit, so the whole loop (waits, wake-ups, idle timeouts, hot swaps,
// consumer overflows, the final drain) is covered.
// Positive controls prove that the counting works in this very build: armed allocations on the main thread, on
// another thread, and an RtLoop whose stage allocates on purpose are all detected.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

#define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include "alloc_counter.hpp"
#include "rt_names.hpp"

namespace {

using namespace imurt::test::rt_names;
namespace alloc = imurt::test::alloc;
using alloc::Counts;
using alloc::snapshot;

void* volatile g_sink = nullptr;  // keeps the compiler from eliding the control allocations
std::atomic<int> g_loop_entered{0};

void arm(void*) {
  alloc::arm_this_thread();
  g_loop_entered.fetch_add(1);
}

RtLoopConfig armed_config() {
  RtLoopConfig cfg;
  cfg.idle_timeout = std::chrono::milliseconds(1);  // many idle timeouts: that path must not allocate either
  cfg.max_batch = 16;
  cfg.realtime.lock_memory = false;  // the test process must not mlockall the shared machine's memory
  cfg.on_loop_enter = arm;
  cfg.on_loop_exit = alloc::disarm_this_thread;
  return cfg;
}

ImuCalibration calibration(double scale) {
  ImuCalibration cal;
  cal.acc.K = Eigen::Vector3d::Constant(scale);
  cal.acc.b = Eigen::Vector3d(0.1, -0.2, 0.3) * scale;
  cal.gyr.T(0, 1) = 0.01 * scale;
  cal.gyr.b = Eigen::Vector3d::Constant(0.001 * scale);
  return cal;
}

// Stage that allocates on its thread when told to: the positive control for the loop path.
struct AllocatingStage {
  bool allocate = true;
  void operator()(ImuSample& s) const noexcept {
    if (allocate) {
      g_sink = std::malloc(32);
      std::free(g_sink);
      auto* v = new (std::nothrow) std::uint64_t(s.sequence);
      g_sink = v;
      delete v;
    }
  }
};

TEST(NoAllocation, CounterSeesArmedAllocationsOnThisThread) {
  ASSERT_TRUE(alloc::hooks_installed()) << "sanitizer malloc hooks could not be installed";
  const Counts before = snapshot();
  {
    const alloc::CountOnThisThread counting;
    g_sink = std::malloc(24);
    std::free(g_sink);
    g_sink = std::calloc(3, 8);
    g_sink = std::realloc(g_sink, 100);
    std::free(g_sink);
    g_sink = ::operator new(40);
    ::operator delete(g_sink);
    auto* arr = new std::uint32_t[10];
    g_sink = arr;
    delete[] arr;
  }
  const Counts after = snapshot();
  EXPECT_GE(after.allocs - before.allocs, 5u);
  EXPECT_GE(after.frees - before.frees, 4u);
  // Disarmed: not counted.
  g_sink = std::malloc(24);
  std::free(g_sink);
  EXPECT_EQ(snapshot().allocs, after.allocs);
}

TEST(NoAllocation, CounterSeesArmedAllocationsOnAnotherThread) {
  const Counts before = snapshot();
  std::thread t([] {
    const alloc::CountOnThisThread counting;
    std::vector<int> v;
    for (int i = 0; i < 100; ++i) v.push_back(i);
    g_sink = v.data();
  });
  t.join();
  EXPECT_GE(snapshot().allocs - before.allocs, 1u);
}

TEST(NoAllocation, CounterSeesAnAllocatingStageInTheLoop) {
  imurt::ring::SpscRing<ImuSample> input(64), out(64);
  imurt::ring::Doorbell bell;
  RtLoop<AllocatingStage> loop(input, bell, AllocatingStage{}, armed_config());
  loop.add_consumer(out);
  const int entered_before = g_loop_entered.load();
  (void)loop.start();
  const Counts before = snapshot();
  for (std::uint32_t i = 0; i < 10; ++i) {
    ImuSample s;
    s.sequence = i;
    ASSERT_TRUE(input.try_push(s));
    bell.ring();
  }
  loop.stop();
  const Counts after = snapshot();
  EXPECT_EQ(g_loop_entered.load(), entered_before + 1) << "on_loop_enter hook not called";
  EXPECT_EQ(loop.stats().processed, 10u);
  EXPECT_GE(after.allocs - before.allocs, 20u) << "the allocating stage was not detected";
  EXPECT_GE(after.frees - before.frees, 20u);
}

// The real check: thousands of samples through RtLoop<FloatCorrector> with two consumers (one overflowing), wake-ups,
// idle timeouts and hot swaps of the calibration under load. Zero allocations and frees on the RT thread.
TEST(NoAllocation, RtLoopAllocatesNothingAfterStartUp) {
  imurt::ring::SpscRing<ImuSample> input(1024), fast(4096), slow(16);
  imurt::ring::Doorbell in_bell, fast_bell;
  const Counts at_start = snapshot();
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, armed_config());
  loop.add_consumer(fast, &fast_bell);
  loop.add_consumer(slow);  // never drained: overflows after 16 samples, every later push is a counted drop
  const int entered_before = g_loop_entered.load();
  const auto status = loop.start();
  std::printf("enter_realtime: %s\n", status.ok() ? "ok" : status.warning.c_str());
  ASSERT_EQ(g_loop_entered.load(), entered_before + 1);

  constexpr std::uint32_t kSamples = 20'000;
  std::atomic<bool> publishing{true};
  std::thread publisher([&] {
    for (int g = 1; publishing.load(); ++g) {
      loop.publish_stage(FloatCorrector(calibration(1.0 + 0.001 * (g % 50))));
      std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
  });
  std::uint32_t received = 0;
  std::thread consumer([&] {
    while (received < kSamples) {
      ImuSample s;
      const auto seen = fast_bell.epoch();
      if (fast.try_pop(s)) {
        ++received;
        continue;
      }
      fast_bell.wait_for(seen, std::chrono::milliseconds(200));
    }
  });
  for (std::uint32_t i = 0; i < kSamples; ++i) {
    ImuSample s;
    s.sequence = i;
    s.acc = {1.0f, 2.0f, 9.8f};
    while (!input.try_push(s)) std::this_thread::yield();
    in_bell.ring();
    if (i % 1000 == 999) std::this_thread::sleep_for(std::chrono::milliseconds(3));  // idle periods
  }
  consumer.join();
  publishing.store(false);
  publisher.join();
  loop.stop();
  const Counts at_end = snapshot();

  const auto st = loop.stats();
  EXPECT_EQ(st.processed, kSamples);
  EXPECT_EQ(received, kSamples);
  EXPECT_EQ(st.consumer_dropped[0], 0u);
  EXPECT_EQ(st.consumer_dropped[1], kSamples - 16u);
  EXPECT_GT(st.stage_swaps, 0u) << "hot swaps must be part of the checked run";
  EXPECT_GT(st.idle_timeouts, 0u);
  EXPECT_GT(st.wakeups, 0u);
  EXPECT_EQ(at_end.allocs - at_start.allocs, 0u) << "heap allocations on the RT thread after start-up";
  EXPECT_EQ(at_end.frees - at_start.frees, 0u) << "heap frees on the RT thread after start-up";
}

}  // namespace
