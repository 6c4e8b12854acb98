// StampClock: monotonic mapped time + offset, strictly increasing across resets.
#include <gtest/gtest.h>

#include "imurt/daemon/stamp.hpp"

using imurt::daemon::StampClock;

TEST(DaemonStamp, AddsTheOffsetAndNeverGoesBackwards) {
  StampClock c(1'000'000'000'000);
  EXPECT_EQ(c.stamp(10), 1'000'000'000'010);
  EXPECT_EQ(c.stamp(20), 1'000'000'000'020);
  // A sensor reset / reconnect whose mapping restarts earlier: the stamp moves just past the last one.
  EXPECT_EQ(c.stamp(5), 1'000'000'000'021);
  EXPECT_EQ(c.stamp(20), 1'000'000'000'022);
  EXPECT_EQ(c.clamped(), 2u);
  EXPECT_EQ(c.stamp(100), 1'000'000'000'100);
  EXPECT_EQ(c.clamped(), 2u);
}

TEST(DaemonStamp, RealtimeOffsetIsTheWallClockMinusMonotonic) {
  const imurt::Nanoseconds off = imurt::daemon::realtime_offset_now();
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const imurt::Nanoseconds real = static_cast<imurt::Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
  EXPECT_LT(std::llabs(imurt::monotonic_now() + off - real), 50'000'000);
}
