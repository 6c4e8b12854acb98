// Pipeline with the corrector on the driver thread (CorrectorThread::kDriver), against the in-process fake IG1:
// the calibration is applied to every sample, a published calibration takes effect, the counters are the RT loop's,
// the RT thread's CPU is zero (there is none), and the driver thread allocates nothing while it streams.
// The shared allocation counter (tests/support/alloc_counter.hpp) is defined in this file.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include "alloc_counter.hpp"
#include "fake_device.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/transport/transport.hpp"

using namespace imurt;
using imurt::testing::FakeDevice;
namespace alloc = imurt::test::alloc;

namespace {

std::string link_path(const char* name) {
  return ::testing::TempDir() + "imurt_pipeline_" + name;
}

corrector::ImuCalibration acc_scale(double k) {
  corrector::ImuCalibration cal;
  cal.acc.K = Eigen::Vector3d::Constant(k);
  return cal;
}

pipeline::ImuPipelineConfig one_thread_config() {
  pipeline::ImuPipelineConfig cfg;
  cfg.corrector_thread = pipeline::CorrectorThread::kDriver;
  cfg.session.stream_rate_hz = 250;
  cfg.session.reconnect = false;
  cfg.rt.realtime.lock_memory = false;  // a test must not mlockall the shared machine's memory
  return cfg;
}

// Pops until `n` samples arrived or 3 s passed.
void pop_until(pipeline::ImuPipeline& p, std::vector<ImuSample>& out, std::size_t n) {
  const Nanoseconds give_up = monotonic_now() + 3'000'000'000;
  ImuSample s;
  while (out.size() < n && monotonic_now() < give_up) {
    const std::uint32_t seen = p.output_bell().epoch();
    bool any = false;
    while (p.output().try_pop(s)) {
      out.push_back(s);
      any = true;
    }
    if (!any) p.output_bell().wait_for(seen, std::chrono::milliseconds(20));
  }
}

// The acc scale a sample was corrected with: corrected / (fake value in m/s^2) on the largest axis.
double applied_scale(const ImuSample& x) {
  float acc[3], gyr[3];
  imurt::testing::fake_values((x.sensor_ticks - 1000) / 2, true, acc, gyr);  // ticks 1000 + 2 k at 250 Hz
  int a = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(acc[i]) > std::abs(acc[a])) a = i;
  return static_cast<double>(x.acc[a]) / (static_cast<double>(acc[a]) * kStandardGravity);
}

}  // namespace

TEST(PipelineOneThread, CorrectsEverySampleOnTheDriverThreadAndTakesUpAPublishedCalibration) {
  FakeDevice dev(link_path("one_thread"));
  dev.start();
  auto transport = transport::make_serial_transport(dev.link(), 921600);
  pipeline::ImuPipelineConfig cfg = one_thread_config();
  cfg.calibration = acc_scale(2.0);
  pipeline::ImuPipeline p(*transport, cfg);
  const Status r = p.start();
  ASSERT_TRUE(r) << r.error().message;
  std::vector<ImuSample> got;
  pop_until(p, got, 50);
  ASSERT_GE(got.size(), 50u);
  p.publish_calibration(acc_scale(3.0));
  pop_until(p, got, got.size() + 50);
  const pipeline::ThreadCpu cpu = p.thread_cpu();
  p.stop();
  ImuSample s;
  while (p.output().try_pop(s)) got.push_back(s);

  const pipeline::ImuPipelineStats st = p.stats();
  EXPECT_EQ(st.rt.processed, got.size());
  EXPECT_EQ(st.rt.processed, st.session.samples);
  EXPECT_EQ(st.rt.stage_swaps, 1u);
  EXPECT_EQ(st.output_dropped, 0u);
  EXPECT_EQ(st.session.ring_overflows, 0u);
  EXPECT_EQ(st.rt.wakeups, 0u) << "one thread: nothing waits on the raw ring";
  EXPECT_GT(cpu.driver_ns, 0);
  EXPECT_EQ(cpu.rt_ns, 0) << "one thread: no RT thread to charge";
  // Every sample corrected with scale 2 until the swap, then 3, never anything else, never back.
  std::size_t twos = 0, threes = 0;
  bool swapped = false;
  for (const ImuSample& x : got) {
    EXPECT_TRUE(x.flags & kFlagCorrected);
    const double k = applied_scale(x);
    if (std::abs(k - 3.0) < 1e-4) {
      swapped = true;
      ++threes;
    } else {
      EXPECT_NEAR(k, 2.0, 1e-4) << "sample " << x.sequence;
      EXPECT_FALSE(swapped) << "scale 2 after the swap, sample " << x.sequence;
      ++twos;
    }
  }
  EXPECT_GE(twos, 50u);
  EXPECT_GE(threes, 40u);
  dev.stop();
}

namespace {
std::atomic<int> g_armed_threads{0};
void arm(void*) {
  alloc::arm_this_thread();
  g_armed_threads.fetch_add(1);
}
void disarm(void*) {
  alloc::disarm_this_thread();
}
}  // namespace

// The driver thread is armed from the first instruction of its streaming loop to the last (the hooks of cfg.rt run
// on it in this mode): reads, parsing, clock mapping, the corrector, the output pushes and imurt::ring::Doorbell rings,
// hot swaps. Both read modes: a wake-up per frame, and periodic reads (SessionConfig::read_period_ns, absolute sleeps).
class PipelineOneThreadAlloc : public ::testing::TestWithParam<Nanoseconds> {};
INSTANTIATE_TEST_SUITE_P(ReadPeriod, PipelineOneThreadAlloc, ::testing::Values(0, 10'000'000),
                         [](const ::testing::TestParamInfo<Nanoseconds>& i) {
                           return i.param == 0 ? std::string("EveryFrame") : std::string("Every10ms");
                         });

TEST_P(PipelineOneThreadAlloc, DriverThreadAllocatesNothingWhileItStreams) {
  ASSERT_TRUE(alloc::hooks_installed()) << "sanitizer malloc hooks could not be installed";
  FakeDevice dev(link_path(GetParam() == 0 ? "one_thread_alloc" : "one_thread_alloc_periodic"));
  dev.start();
  auto transport = transport::make_serial_transport(dev.link(), 921600);
  pipeline::ImuPipelineConfig cfg = one_thread_config();
  cfg.session.read_period_ns = GetParam();
  cfg.rt.on_loop_enter = arm;
  cfg.rt.on_loop_exit = disarm;
  pipeline::ImuPipeline p(*transport, cfg);
  const int armed_before = g_armed_threads.load();
  const alloc::Counts before = alloc::snapshot();
  ASSERT_TRUE(p.start());
  std::vector<ImuSample> got;
  got.reserve(1000);
  pop_until(p, got, 150);
  p.publish_calibration(acc_scale(1.5));  // allocation-free for the driver thread too
  pop_until(p, got, 300);                 // > 1 s: crosses clock-mapping buckets
  p.stop();
  const alloc::Counts counted = alloc::snapshot() - before;
  EXPECT_EQ(g_armed_threads.load(), armed_before + 1) << "on_loop_enter did not run on the driver thread";
  EXPECT_GE(got.size(), 300u);
  EXPECT_EQ(p.stats().rt.stage_swaps, 1u);
  EXPECT_EQ(counted.allocs, 0u) << "allocations on the driver thread during " << got.size() << " samples";
  EXPECT_EQ(counted.frees, 0u) << "frees on the driver thread during " << got.size() << " samples";
  dev.stop();
}

// Positive control in this executable: an allocation on an armed thread is seen.
TEST(PipelineOneThread, CounterSeesAnArmedAllocation) {
  const alloc::Counts before = alloc::snapshot();
  {
    const alloc::CountOnThisThread counting;
    auto* v = new std::vector<int>(10);
    delete v;
  }
  EXPECT_GE((alloc::snapshot() - before).allocs, 1u);
}
