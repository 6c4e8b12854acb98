// Proves that RtLoop performs no heap allocation (and no free) on its thread after start-up.
//
// How: this binary replaces every global operator new/delete variant, and counts every malloc-family call:
//  - release builds: malloc, calloc, realloc, reallocarray, free, aligned_alloc, posix_memalign, memalign, valloc and
//    pvalloc are defined here and forward to glibc's __libc_* entry points;
//  - ASan/TSan builds: the sanitizer owns malloc (defining it here would bypass its allocator), so the sanitizer's
//    own hook, __sanitizer_install_malloc_and_free_hooks, reports every malloc/free instead. Same check, no skip.
// A call is counted only while the calling thread is "armed" (thread_local flag). The RT thread arms itself in the
// RtLoop's on_loop_enter hook (called after all set-up) and disarms in on_loop_exit, so the whole loop (waits,
// wake-ups, idle timeouts, hot swaps, consumer overflows, the final drain) is covered.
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

#include "imurt/calib/model.hpp"
#include "imurt/ring/spsc_ring.hpp"
#include "imurt/rt/rt_loop.hpp"
#include "imurt/types.hpp"

namespace {

// Constant-initialised thread_local in the executable: static TLS, reading it never allocates.
thread_local bool t_armed = false;
std::atomic<std::uint64_t> g_allocs{0};  // malloc-family allocations and operator new while armed
std::atomic<std::uint64_t> g_frees{0};   // free / operator delete while armed

inline void note_alloc() noexcept {
  if (t_armed) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
inline void note_free(const void* p) noexcept {
  if (t_armed && p != nullptr) g_frees.fetch_add(1, std::memory_order_relaxed);
}

void* checked(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
// Out of line so that the compiler does not inline free() into callers of delete and warn about new/free pairing.
[[gnu::noinline]] void release(void* p) noexcept {
  note_free(p);
  std::free(p);
}
void* aligned(std::size_t n, std::align_val_t a) noexcept {
  void* p = nullptr;
  const std::size_t al = std::max(static_cast<std::size_t>(a), sizeof(void*));
  return posix_memalign(&p, al, n ? n : 1) == 0 ? p : nullptr;
}

}  // namespace

// ---- global operator new / delete: every replaceable variant ----
void* operator new(std::size_t n) {
  note_alloc();
  return checked(std::malloc(n ? n : 1));
}
void* operator new[](std::size_t n) {
  note_alloc();
  return checked(std::malloc(n ? n : 1));
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note_alloc();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  note_alloc();
  return std::malloc(n ? n : 1);
}
void* operator new(std::size_t n, std::align_val_t a) {
  note_alloc();
  return checked(aligned(n, a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  note_alloc();
  return checked(aligned(n, a));
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  note_alloc();
  return aligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  note_alloc();
  return aligned(n, a);
}
void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  release(p);
}

// ---- malloc family ----
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define IMURT_COUNT_VIA_SANITIZER_HOOKS 1
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
// The hooks see operator new too (it calls malloc): an armed `new` counts twice, which is fine for "must be zero".
void sanitizer_malloc_hook(const volatile void*, std::size_t) {
  note_alloc();
}
void sanitizer_free_hook(const volatile void* p) {
  note_free(const_cast<const void*>(p));
}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(sanitizer_malloc_hook, sanitizer_free_hook);
}  // namespace
#else
#define IMURT_COUNT_VIA_SANITIZER_HOOKS 0
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);

void* malloc(std::size_t n) {
  note_alloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  note_alloc();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  note_alloc();
  return __libc_realloc(p, n);
}
void* reallocarray(void* p, std::size_t n, std::size_t m) {
  note_alloc();
  if (m != 0 && n > static_cast<std::size_t>(-1) / m) {
    errno = ENOMEM;
    return nullptr;
  }
  return __libc_realloc(p, n * m);
}
void free(void* p) {
  note_free(p);
  __libc_free(p);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  note_alloc();
  return __libc_memalign(al, n);
}
void* memalign(std::size_t al, std::size_t n) {
  note_alloc();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  note_alloc();
  if (al < sizeof(void*) || (al & (al - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(al, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t n) {
  note_alloc();
  return __libc_valloc(n);
}
void* pvalloc(std::size_t n) {
  note_alloc();
  return __libc_pvalloc(n);
}
}  // extern "C"
#endif

namespace {

using imurt::Doorbell;
using imurt::ImuSample;
using imurt::SpscRing;
using imurt::calib::FloatCorrector;
using imurt::calib::ImuCalibration;
using imurt::rt::RtLoop;
using imurt::rt::RtLoopConfig;

void* volatile g_sink = nullptr;  // keeps the compiler from eliding the control allocations
std::atomic<int> g_loop_entered{0};

void arm(void*) {
  t_armed = true;
  g_loop_entered.fetch_add(1);
}
void disarm(void*) {
  t_armed = false;
}

struct Counts {
  std::uint64_t allocs, frees;
};
Counts snapshot() {
  return {g_allocs.load(), g_frees.load()};
}

RtLoopConfig armed_config() {
  RtLoopConfig cfg;
  cfg.idle_timeout = std::chrono::milliseconds(1);  // many idle timeouts: that path must not allocate either
  cfg.max_batch = 16;
  cfg.realtime.lock_memory = false;  // the test process must not mlockall the shared machine's memory
  cfg.on_loop_enter = arm;
  cfg.on_loop_exit = disarm;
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
#if IMURT_COUNT_VIA_SANITIZER_HOOKS
  ASSERT_EQ(g_hooks_installed, 1) << "sanitizer malloc hooks could not be installed";
#endif
  const Counts before = snapshot();
  t_armed = true;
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
  t_armed = false;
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
    t_armed = true;
    std::vector<int> v;
    for (int i = 0; i < 100; ++i) v.push_back(i);
    g_sink = v.data();
    t_armed = false;
  });
  t.join();
  EXPECT_GE(snapshot().allocs - before.allocs, 1u);
}

TEST(NoAllocation, CounterSeesAnAllocatingStageInTheLoop) {
  SpscRing<ImuSample> input(64), out(64);
  Doorbell bell;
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
  SpscRing<ImuSample> input(1024), fast(4096), slow(16);
  Doorbell in_bell, fast_bell;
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
