// RtLoop end to end (stage + consumers), per-consumer drops, hot swap under load, stage lifetime counting, stop
// semantics and enter_realtime() status. Threaded: also runs under TSan.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "imurt/rt/realtime.hpp"
#include "rt_names.hpp"

namespace {

using namespace imurt::test::rt_names;
using namespace std::chrono_literals;

#if defined(__SANITIZE_THREAD__)
constexpr std::uint32_t kSamples = 20'000;
#else
constexpr std::uint32_t kSamples = 100'000;
#endif

RtLoopConfig test_config() {
  RtLoopConfig cfg;
  cfg.realtime.lock_memory = false;  // never mlockall the shared test machine
  cfg.idle_timeout = 5ms;
  return cfg;
}

ImuSample raw_sample(std::uint32_t i) {
  ImuSample s;
  s.sequence = i;
  s.host_time_ns = 1'000'000 + static_cast<imurt::Nanoseconds>(i) * 2'500'000;
  s.flags = imurt::kFlagAcc | imurt::kFlagGyr;
  const float x = static_cast<float>(i % 1000) * 0.01f;
  s.acc = {x, -x, 9.8f + x};
  s.gyr = {0.1f * x, 0.2f, -0.3f * x};
  return s;
}

// Pops everything from `ring` until `n` samples arrived (sleeping on `bell`); records them.
void consume(imurt::ring::SpscRing<ImuSample>& ring, imurt::ring::Doorbell& bell, std::uint32_t n,
             std::vector<ImuSample>& out) {
  out.reserve(n);
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
    ImuSample s;
    const auto seen = bell.epoch();
    if (ring.try_pop(s)) {
      out.push_back(s);
      continue;
    }
    bell.wait_for(seen, 100ms);
  }
}

void produce(imurt::ring::SpscRing<ImuSample>& ring, imurt::ring::Doorbell& bell, std::uint32_t n) {
  for (std::uint32_t i = 0; i < n; ++i) {
    while (!ring.try_push(raw_sample(i))) std::this_thread::yield();
    bell.ring();
  }
}

TEST(RtLoop, CorrectsAndFansOutToTwoConsumersInOrder) {
  ImuCalibration cal;
  cal.acc.T << 1, 0.01, -0.02, 0, 1, 0.005, 0, 0, 1;
  cal.acc.K << 1.01, 0.98, 1.002;
  cal.acc.b << 0.05, -0.1, 0.2;
  cal.gyr.K << 0.99, 1.02, 1.0;
  cal.gyr.b << 0.001, -0.002, 0.003;
  const FloatCorrector corrector(cal);

  imurt::ring::SpscRing<ImuSample> input(512), out_a(kSamples), out_b(kSamples);
  imurt::ring::Doorbell in_bell, bell_a, bell_b;
  RtLoop<FloatCorrector> loop(input, in_bell, corrector, test_config());
  EXPECT_EQ(loop.add_consumer(out_a, &bell_a), 0u);
  EXPECT_EQ(loop.add_consumer(out_b, &bell_b), 1u);
  const auto status = loop.start();
  EXPECT_TRUE(status.ok()) << status.warning;  // nothing requested that could be refused
  EXPECT_TRUE(loop.running());

  std::vector<ImuSample> got_a, got_b;
  std::thread ca([&] { consume(out_a, bell_a, kSamples, got_a); });
  std::thread cb([&] { consume(out_b, bell_b, kSamples, got_b); });
  produce(input, in_bell, kSamples);
  ca.join();
  cb.join();
  loop.stop();
  EXPECT_FALSE(loop.running());

  ASSERT_EQ(got_a.size(), kSamples);
  ASSERT_EQ(got_b.size(), kSamples);
  std::uint64_t wrong = 0;
  for (std::uint32_t i = 0; i < kSamples; ++i) {
    ImuSample expect = raw_sample(i);
    corrector(expect);
    for (const auto* v : {&got_a[i], &got_b[i]}) {
      bool ok = v->sequence == i && v->host_time_ns == expect.host_time_ns && (v->flags & imurt::kFlagCorrected);
      for (int k = 0; k < 3; ++k) {
        ok = ok && std::abs(v->acc[k] - expect.acc[k]) <= 1e-5f && std::abs(v->gyr[k] - expect.gyr[k]) <= 1e-6f;
      }
      wrong += ok ? 0 : 1;
    }
  }
  EXPECT_EQ(wrong, 0u);
  // The corrector changed something (guards against a no-op stage passing the check).
  EXPECT_NE(got_a[5].acc[0], raw_sample(5).acc[0]);

  const auto st = loop.stats();
  EXPECT_EQ(st.processed, kSamples);
  EXPECT_EQ(st.consumers, 2u);
  EXPECT_EQ(st.consumer_dropped[0], 0u);
  EXPECT_EQ(st.consumer_dropped[1], 0u);
  std::uint64_t hist_total = 0;
  for (auto c : st.service_histogram) hist_total += c;
  EXPECT_EQ(hist_total, kSamples);
  EXPECT_GT(st.max_service_ns, 0u);
  EXPECT_GE(st.service_quantile_ns(1.0), st.service_quantile_ns(0.5));
  EXPECT_EQ(st.stage_swaps, 0u);
}

TEST(RtLoop, SlowConsumerDropsAreCountedAndDoNotDisturbTheOthers) {
  constexpr std::uint32_t n = 5000;
  imurt::ring::SpscRing<ImuSample> input(n), fast(n), stuck(8);
  imurt::ring::Doorbell in_bell, fast_bell;
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, test_config());
  loop.add_consumer(stuck);  // nobody drains it
  loop.add_consumer(fast, &fast_bell);
  (void)loop.start();
  std::vector<ImuSample> got;
  std::thread c([&] { consume(fast, fast_bell, n, got); });
  produce(input, in_bell, n);
  c.join();
  loop.stop();
  const auto st = loop.stats();
  EXPECT_EQ(st.processed, n);
  EXPECT_EQ(st.consumer_dropped[0], n - 8u);
  EXPECT_EQ(st.consumer_dropped[1], 0u);
  ASSERT_EQ(got.size(), n);
  for (std::uint32_t i = 0; i < n; ++i) ASSERT_EQ(got[i].sequence, i);
  // The stuck ring holds the first 8 samples, not later ones.
  ImuSample s;
  for (std::uint32_t i = 0; i < 8; ++i) {
    ASSERT_TRUE(stuck.try_pop(s));
    EXPECT_EQ(s.sequence, i);
  }
}

// A stage whose parameters are 16 copies of a generation number: a torn (half-published) stage is detectable.
struct GenerationStage {
  std::array<std::uint32_t, 16> words{};
  static constexpr std::uint32_t kTorn = 1u << 31;
  explicit GenerationStage(std::uint32_t g = 0) { words.fill(g); }
  void operator()(ImuSample& s) const noexcept {
    bool same = true;
    for (auto w : words) same = same && (w == words[0]);
    s.sensor_ticks = words[0] | (same ? 0u : kTorn);
  }
};

TEST(RtLoop, HotSwapUnderLoadIsNeverTornAndTakesEffect) {
  imurt::ring::SpscRing<ImuSample> input(256), out(1024);
  imurt::ring::Doorbell in_bell, out_bell;
  RtLoop<GenerationStage> loop(input, in_bell, GenerationStage(0), test_config());
  loop.add_consumer(out, &out_bell);
  (void)loop.start();

  std::atomic<bool> stop_all{false};
  std::atomic<std::uint32_t> last_published{0};
  std::thread publisher([&] {
    for (std::uint32_t g = 1; g <= 2000 && !stop_all.load(); ++g) {
      loop.publish_stage(GenerationStage(g));
      last_published.store(g);
      if (g % 16 == 0) std::this_thread::sleep_for(50us);
    }
  });
  std::uint64_t torn = 0, backwards = 0, received = 0;
  std::atomic<std::uint32_t> last_gen{0};
  std::atomic<bool> loop_stopped{false};
  std::thread consumer([&] {
    while (!loop_stopped.load() || !out.empty()) {
      ImuSample s;
      const auto seen = out_bell.epoch();
      if (!out.try_pop(s)) {
        out_bell.wait_for(seen, 5ms);
        continue;
      }
      ++received;
      if (s.sensor_ticks & GenerationStage::kTorn) ++torn;
      const std::uint32_t g = s.sensor_ticks & ~GenerationStage::kTorn;
      if (g < last_gen) ++backwards;
      last_gen = g;
    }
  });
  std::uint32_t i = 0;
  for (; i < kSamples; ++i) {
    while (!input.try_push(raw_sample(i))) std::this_thread::yield();
    in_bell.ring();
  }
  publisher.join();
  // After the last publication, new samples must carry the last generation.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (loop.stats().stage_swaps == 0 || last_gen != last_published.load()) {
    if (std::chrono::steady_clock::now() > deadline) break;
    if (input.try_push(raw_sample(i))) {
      ++i;
      in_bell.ring();
    }
    std::this_thread::sleep_for(100us);
  }
  stop_all.store(true);
  loop.stop();
  loop_stopped.store(true);
  consumer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last_gen.load(), 2000u);
  EXPECT_EQ(loop.published(), 2000u);
  const auto st = loop.stats();
  EXPECT_GT(st.stage_swaps, 0u);
  EXPECT_LE(st.stage_swaps, 2000u);
  EXPECT_EQ(st.processed, received + st.consumer_dropped[0]) << "every processed sample delivered or counted";
}

// Counts constructions, destructions and copy-assignments of a stage: the loop makes exactly three copies up front,
// hot swaps only assign into them, and everything is destroyed with the loop.
struct CountedStage {
  static inline std::atomic<int> constructed{0}, destroyed{0}, assigned{0};
  static inline std::atomic<std::uint64_t> calls{0};
  int tag = 0;
  CountedStage() { constructed.fetch_add(1); }
  CountedStage(const CountedStage& o) : tag(o.tag) { constructed.fetch_add(1); }
  CountedStage& operator=(const CountedStage& o) {
    tag = o.tag;
    assigned.fetch_add(1);
    return *this;
  }
  ~CountedStage() { destroyed.fetch_add(1); }
  void operator()(ImuSample& s) const noexcept {
    calls.fetch_add(1, std::memory_order_relaxed);
    s.sensor_ticks = static_cast<std::uint32_t>(tag);
  }
};

TEST(RtLoop, StageCopiesAreMadeOnceAndAllDestroyed) {
  const CountedStage proto;
  const int c0 = CountedStage::constructed.load(), d0 = CountedStage::destroyed.load();
  const int a0 = CountedStage::assigned.load();
  const std::uint64_t calls0 = CountedStage::calls.load();
  {
    imurt::ring::SpscRing<ImuSample> input(64), out(8192);
    imurt::ring::Doorbell in_bell;
    RtLoop<CountedStage> loop(input, in_bell, proto, test_config());
    loop.add_consumer(out);
    EXPECT_EQ(CountedStage::constructed.load() - c0, 3);
    (void)loop.start();
    std::thread publisher([&] {
      for (int k = 0; k < 100; ++k) {
        loop.publish_stage(proto);
        std::this_thread::sleep_for(20us);
      }
    });
    produce(input, in_bell, 5000);
    publisher.join();
    loop.stop();
    EXPECT_EQ(CountedStage::constructed.load() - c0, 3) << "no stage constructed after start-up";
    EXPECT_EQ(CountedStage::destroyed.load() - d0, 0);
    EXPECT_EQ(CountedStage::assigned.load() - a0, 100);
    EXPECT_EQ(CountedStage::calls.load() - calls0, 5000u);
    EXPECT_EQ(loop.stats().processed, 5000u);
  }
  EXPECT_EQ(CountedStage::destroyed.load() - d0, 3);
  EXPECT_EQ(CountedStage::constructed.load() - CountedStage::destroyed.load(), 1) << "only `proto` remains";
}

TEST(RtLoop, StopDeliversWhatWasAlreadyQueued) {
  imurt::ring::SpscRing<ImuSample> input(256), out(256);
  imurt::ring::Doorbell in_bell;
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, test_config());
  loop.add_consumer(out);
  for (std::uint32_t i = 0; i < 200; ++i) ASSERT_TRUE(input.try_push(raw_sample(i)));
  (void)loop.start();
  loop.stop();
  EXPECT_EQ(loop.stats().processed, 200u);
  EXPECT_EQ(out.size_approx(), 200u);
}

TEST(RtLoop, IdleLoopTimesOutAndStopsPromptly) {
  imurt::ring::SpscRing<ImuSample> input(16), out(16);
  imurt::ring::Doorbell in_bell;
  auto cfg = test_config();
  cfg.idle_timeout = 2ms;
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, cfg);
  loop.add_consumer(out);
  (void)loop.start();
  std::this_thread::sleep_for(30ms);
  const auto t0 = std::chrono::steady_clock::now();
  loop.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_GT(loop.stats().idle_timeouts, 0u);
  EXPECT_EQ(loop.stats().processed, 0u);
}

TEST(RtLoop, ThreadCpuClockReadsTheLoopThreadOnly) {
  imurt::ring::SpscRing<ImuSample> input(1024), out(1024);
  imurt::ring::Doorbell in_bell;
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, test_config());
  loop.add_consumer(out);
  EXPECT_EQ(loop.thread_cpu_ns(), -1);  // not started
  (void)loop.start();
  const std::int64_t c0 = loop.thread_cpu_ns();
  EXPECT_GE(c0, 0);
  // Burn CPU on this thread: the loop's clock must not count it (it is that thread's clock, not the process's).
  const std::int64_t mine0 = imurt::rt::thread_cpu_ns(pthread_self());
  volatile double x = 1;
  while (imurt::rt::thread_cpu_ns(pthread_self()) - mine0 < 50'000'000) x = x * 1.0000001;
  const std::int64_t c1 = loop.thread_cpu_ns();
  EXPECT_GE(c1, c0);
  EXPECT_LT(c1 - c0,
            40'000'000);  // an idle loop (imurt::ring::Doorbell sleeps) used far less than the 50 ms burnt here
  // Work for the loop makes its clock advance.
  ImuSample s;
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(input.try_push(s));
  }
  in_bell.ring();
  while (loop.stats().processed < 1000) std::this_thread::yield();
  EXPECT_GT(loop.thread_cpu_ns(), c0);
  loop.stop();
  EXPECT_EQ(loop.thread_cpu_ns(), -1);
}

TEST(RtLoop, ConsumerTableErrors) {
  imurt::ring::SpscRing<ImuSample> input(16);
  std::vector<std::unique_ptr<imurt::ring::SpscRing<ImuSample>>> outs;
  imurt::ring::Doorbell in_bell;
  RtLoop<FloatCorrector> loop(input, in_bell, FloatCorrector{}, test_config());
  for (std::size_t k = 0; k < imurt::rt::kMaxConsumers; ++k) {
    outs.push_back(std::make_unique<imurt::ring::SpscRing<ImuSample>>(16));
    loop.add_consumer(*outs.back());
  }
  imurt::ring::SpscRing<ImuSample> extra(16);
  EXPECT_THROW(loop.add_consumer(extra), std::logic_error);
  (void)loop.start();
  EXPECT_THROW((void)loop.start(), std::logic_error);
  loop.stop();
}

TEST(RtLoopStats, QuantilesFromHistogram) {
  imurt::rt::RtLoopStats st;
  EXPECT_EQ(st.service_quantile_ns(0.5), 0u);
  st.service_histogram[6] = 90;  // [32, 64) ns
  st.service_histogram[10] = 9;  // [512, 1024) ns
  st.service_histogram[20] = 1;  // ~1 ms
  EXPECT_EQ(st.service_quantile_ns(0.5), 64u);
  EXPECT_EQ(st.service_quantile_ns(0.95), 1024u);
  EXPECT_EQ(st.service_quantile_ns(1.0), 1u << 20);
}

TEST(EnterRealtime, NothingRequestedIsOk) {
  imurt::rt::RealtimeStatus st;
  std::thread t([&] { st = imurt::rt::enter_realtime(0, -1, {.lock_memory = false, .stack_prefault_bytes = 65536}); });
  t.join();
  EXPECT_TRUE(st.ok()) << st.warning;
  EXPECT_FALSE(st.fifo);
  EXPECT_FALSE(st.pinned);
  EXPECT_FALSE(st.memory_locked);
}

TEST(EnterRealtime, FifoAndPinningAreGrantedOrExplained) {
  imurt::rt::RealtimeStatus st;
  int policy = -1, cpu = -1;
  std::thread t([&] {
    st = imurt::rt::enter_realtime(1, 0, {.lock_memory = false, .stack_prefault_bytes = 16384});
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &policy, &sp);
    cpu = sched_getcpu();
  });
  t.join();
  if (st.fifo) {
    EXPECT_EQ(policy, SCHED_FIFO);
  } else {
    EXPECT_NE(policy, SCHED_FIFO);
    EXPECT_NE(st.warning.find("SCHED_FIFO priority 1 refused"), std::string::npos) << st.warning;
    EXPECT_NE(st.warning.find("CAP_SYS_NICE"), std::string::npos) << st.warning;
  }
  if (st.pinned) {
    EXPECT_EQ(cpu, 0);
  } else {
    EXPECT_NE(st.warning.find("CPU 0"), std::string::npos) << st.warning;
  }
  EXPECT_EQ(st.warning.find('\n'), std::string::npos) << "one line";
}

TEST(EnterRealtime, BadCpuIsAWarningNotAFailure) {
  imurt::rt::RealtimeStatus st;
  std::thread t([&] { st = imurt::rt::enter_realtime(0, 100000, {.lock_memory = false}); });
  t.join();
  EXPECT_FALSE(st.pinned);
  EXPECT_NE(st.warning.find("pinning to CPU 100000 failed"), std::string::npos) << st.warning;
}

TEST(EnterRealtime, MemoryLockIsGrantedOrExplained) {
  imurt::rt::RealtimeStatus st;
  std::thread t([&] { st = imurt::rt::enter_realtime(0, -1, {.lock_memory = true}); });
  t.join();
  if (st.memory_locked) {
    munlockall();  // undo MCL_FUTURE for the rest of this test process
    EXPECT_TRUE(st.ok()) << st.warning;
  } else {
    EXPECT_NE(st.warning.find("mlockall"), std::string::npos) << st.warning;
  }
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  EXPECT_FALSE(st.memory_locked);
  EXPECT_NE(st.warning.find("sanitizer"), std::string::npos) << st.warning;
#endif
}

}  // namespace
