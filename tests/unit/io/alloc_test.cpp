// Zero heap allocation per sample on the driver thread after connect: operator new/malloc are counted per thread
// in this binary (replaced global operator new; malloc via __libc_malloc hooks is not portable, so new/delete only
// plus std::function/std::string paths that go through operator new).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "fake_device.hpp"
#include "imurt/io/replay.hpp"
#include "imurt/io/session.hpp"

// The replacements below pair operator new with malloc and operator delete with free, by design; once inlined, GCC
// sees "free of a pointer from operator new" (-Wmismatched-new-delete), which is exactly what replacing them means.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace {
thread_local std::uint64_t t_allocs = 0;
}

void* operator new(std::size_t n) {
  ++t_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++t_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a) {
  ++t_allocs;
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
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

using namespace imurt;
using namespace imurt::io;
using imurt::testing::FakeDevice;

namespace {
struct CountingSink final : SampleSink {
  std::uint64_t n = 0;
  float sum = 0;
  bool on_sample(const ImuSample& s) noexcept override {
    ++n;
    sum += s.acc[0];
    return true;
  }
};
}  // namespace

TEST(DriverAllocation, NoHeapAllocationPerSampleAfterConnect) {
  FakeDevice dev(::testing::TempDir() + "imurt_fake_alloc");
  dev.start();
  auto t = make_serial_transport(dev.link(), 921600);
  CountingSink sink;
  SessionConfig cfg;
  cfg.stream_rate_hz = 250;
  Session s(*t, cfg, sink);
  ASSERT_TRUE(s.connect().ok);
  // warm up: first samples, first clock buckets
  Nanoseconds end = monotonic_now() + 100'000'000;
  while (monotonic_now() < end) ASSERT_TRUE(s.poll(end));
  const std::uint64_t before_allocs = t_allocs;
  const std::uint64_t before_samples = sink.n;
  end = monotonic_now() + 1'200'000'000;  // crosses clock-mapping buckets too
  while (monotonic_now() < end) ASSERT_TRUE(s.poll(end));
  const std::uint64_t samples = sink.n - before_samples;
  EXPECT_GT(samples, 200u);
  EXPECT_EQ(t_allocs - before_allocs, 0u) << "allocations on the driver thread during " << samples << " samples";
  (void)s.stats();
  dev.stop();
}

TEST(DriverAllocation, CountingWorks) {
  const std::uint64_t before = t_allocs;
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(t_allocs - before, 2u);
}
