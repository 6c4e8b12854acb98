// Single-threaded semantics of SpscRing and Doorbell.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <stdexcept>

#include "imurt/core/types.hpp"
#include "imurt/ring/spsc_ring.hpp"

using imurt::ImuSample;
using imurt::ring::Doorbell;
using imurt::ring::SpscRing;

TEST(SpscRing, CapacityRoundsUpToPowerOfTwo) {
  EXPECT_EQ(SpscRing<int>(1).capacity(), 1u);
  EXPECT_EQ(SpscRing<int>(2).capacity(), 2u);
  EXPECT_EQ(SpscRing<int>(3).capacity(), 4u);
  EXPECT_EQ(SpscRing<int>(1000).capacity(), 1024u);
  EXPECT_EQ(SpscRing<int>(1024).capacity(), 1024u);
  EXPECT_EQ(SpscRing<int>::round_up_capacity(1025), 2048u);
}

TEST(SpscRing, RejectsZeroAndHugeCapacity) {
  EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(SpscRing<int>::kMaxCapacity + 1), std::invalid_argument);
  try {
    SpscRing<int> r(0);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("capacity 0"), std::string::npos) << e.what();
  }
}

TEST(SpscRing, LayoutKeepsIndicesApart) {
  EXPECT_EQ(alignof(SpscRing<ImuSample>) % imurt::ring::kCacheLine, 0u);
  EXPECT_GE(sizeof(SpscRing<ImuSample>), 3 * imurt::ring::kCacheLine);
}

TEST(SpscRing, FifoOrderAndWrapAround) {
  SpscRing<std::uint64_t> r(4);
  std::uint64_t next_in = 0, next_out = 0;
  for (int round = 0; round < 100; ++round) {
    const int n = 1 + round % 4;
    for (int i = 0; i < n; ++i) ASSERT_TRUE(r.try_push(next_in++));
    EXPECT_EQ(r.size_approx(), static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      std::uint64_t v = 0;
      ASSERT_TRUE(r.try_pop(v));
      EXPECT_EQ(v, next_out++);
    }
    std::uint64_t v = 12345;
    EXPECT_FALSE(r.try_pop(v));
    EXPECT_EQ(v, 12345u) << "a failed pop leaves its output untouched";
    EXPECT_TRUE(r.empty());
  }
  EXPECT_EQ(r.pushed(), next_in);
  EXPECT_EQ(r.popped(), next_out);
  EXPECT_EQ(r.dropped(), 0u);
}

TEST(SpscRing, FullRingDropsAndCountsWithoutLosingOldData) {
  SpscRing<ImuSample> r(8);
  for (std::uint32_t i = 0; i < 8; ++i) {
    ImuSample s;
    s.sequence = i;
    s.acc = {float(i), 2.0f * float(i), -1.0f};
    ASSERT_TRUE(r.try_push(s));
  }
  EXPECT_EQ(r.size_approx(), 8u);
  ImuSample extra;
  extra.sequence = 999;
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(r.try_push(extra));
  EXPECT_EQ(r.dropped(), 5u);
  EXPECT_EQ(r.pushed(), 8u);
  for (std::uint32_t i = 0; i < 8; ++i) {
    ImuSample s;
    ASSERT_TRUE(r.try_pop(s));
    EXPECT_EQ(s.sequence, i);
    EXPECT_EQ(s.acc[1], 2.0f * float(i));
  }
  // Room again: pushes succeed and the drop count stays.
  EXPECT_TRUE(r.try_push(extra));
  EXPECT_EQ(r.dropped(), 5u);
}

TEST(SpscRing, CapacityOneWorks) {
  SpscRing<int> r(1);
  EXPECT_TRUE(r.try_push(7));
  EXPECT_FALSE(r.try_push(8));
  int v = 0;
  EXPECT_TRUE(r.try_pop(v));
  EXPECT_EQ(v, 7);
  EXPECT_FALSE(r.try_pop(v));
  EXPECT_EQ(r.dropped(), 1u);
}

TEST(SpscRing, MemoryIsAllocatedOnceAndOptionallyLocked) {
  SpscRing<ImuSample> r(1000, imurt::ring::RingMemory::kPrefaultAndLock);
  EXPECT_EQ(r.memory_bytes(), 1024u * sizeof(ImuSample));
  // mlock may be refused by RLIMIT_MEMLOCK in a container; both outcomes are legal, the ring works either way.
  ImuSample s;
  EXPECT_TRUE(r.try_push(s));
  EXPECT_TRUE(r.try_pop(s));
  SUCCEED() << "memory_locked=" << r.memory_locked();
}

namespace {
struct TimedWait {
  bool rung;
  std::chrono::steady_clock::duration took;
};

TimedWait timed_wait(Doorbell& bell, std::uint32_t seen, std::chrono::milliseconds timeout) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool rung = bell.wait_for(seen, timeout);
  return {rung, std::chrono::steady_clock::now() - t0};
}
}  // namespace

TEST(Doorbell, TimesOutWhenNotRung) {
  Doorbell bell;
  const TimedWait w = timed_wait(bell, bell.epoch(), std::chrono::milliseconds(20));
  EXPECT_FALSE(w.rung);
  EXPECT_GE(w.took, std::chrono::milliseconds(15));
  EXPECT_EQ(bell.sleeps(), 1u);
}

TEST(Doorbell, RingBeforeWaitIsNotLost) {
  Doorbell bell;
  const auto seen = bell.epoch();
  bell.ring();  // rung between the epoch read and the wait: wait must return at once, without sleeping
  const TimedWait w = timed_wait(bell, seen, std::chrono::seconds(10));
  EXPECT_TRUE(w.rung);
  EXPECT_LT(w.took, std::chrono::seconds(1));
  EXPECT_EQ(bell.sleeps(), 0u);
}

TEST(Doorbell, WaitUntilChecksPredicate) {
  Doorbell bell;
  SpscRing<int> r(4);
  EXPECT_FALSE(bell.wait_until([&] { return !r.empty(); }, std::chrono::milliseconds(1)));
  ASSERT_TRUE(r.try_push(1));
  bell.ring();
  EXPECT_TRUE(bell.wait_until([&] { return !r.empty(); }, std::chrono::milliseconds(1)));
}
