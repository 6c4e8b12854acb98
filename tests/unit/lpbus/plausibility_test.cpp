// Plausibility checks of data frames (lpbus/plausibility.hpp): StreamCheck's verdicts on sensor id and timestamp
// continuity, and values_in_range's bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "imurt/lpbus/plausibility.hpp"

namespace lp = imurt::lpbus;

namespace {

// Applies StreamCheck's decisions the way the session does: frames in the order they become samples, and the
// frames dropped. A frame is named by its timestamp.
struct Stream {
  explicit Stream(std::uint32_t rate_hz) : check(rate_hz) {}
  lp::StreamCheck check;
  std::vector<std::uint32_t> samples, dropped;
  std::uint32_t held = 0;
  int holds = 0;  // frames that were held (not delivered at once)

  void feed(std::uint32_t ticks, std::uint16_t id = 1) {
    const lp::StreamCheck::Decision d = check.update(id, ticks);
    EXPECT_FALSE(d.release_held && d.drop_held) << "at " << ticks;
    EXPECT_EQ(int{d.deliver} + int{d.hold} + int{d.drop}, 1) << "at " << ticks;
    EXPECT_FALSE(d.drop && (d.release_held || d.drop_held)) << "at " << ticks;
    if (d.release_held) samples.push_back(held);
    if (d.drop_held) dropped.push_back(held);
    if (d.drop) dropped.push_back(ticks);
    if (d.deliver) samples.push_back(ticks);
    if (d.hold) {
      held = ticks;
      ++holds;
    }
  }
  // n frames from ticks t0 on, step ticks apart.
  void run(std::uint32_t t0, std::uint32_t step, int n, std::uint16_t id = 1) {
    for (int i = 0; i < n; ++i) feed(t0 + static_cast<std::uint32_t>(i) * step, id);
  }
  void end() {
    const bool holding = check.holding();
    if (check.finish()) {
      EXPECT_TRUE(holding);
      samples.push_back(held);
    } else if (holding) {
      dropped.push_back(held);
    }
  }
};

std::vector<std::uint32_t> ticks(std::uint32_t t0, std::uint32_t step, int n) {
  std::vector<std::uint32_t> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = t0 + static_cast<std::uint32_t>(i) * step;
  return v;
}

}  // namespace

TEST(StreamCheck, FirstFrameIsHeldUntilTheSecondConfirmsItThenEveryOnTimeFrameGoesAtOnce) {
  Stream s(100);  // 100 Hz: 5 counts of 2 ms
  s.feed(1000);
  EXPECT_TRUE(s.samples.empty());
  EXPECT_TRUE(s.check.holding());
  EXPECT_FALSE(s.check.locked());
  s.feed(1005);
  EXPECT_EQ(s.samples, (std::vector<std::uint32_t>{1000, 1005}));  // the held one first
  EXPECT_TRUE(s.check.locked());
  s.run(1010, 5, 98);
  EXPECT_EQ(s.samples, ticks(1000, 5, 100));
  EXPECT_EQ(s.holds, 1);  // only the first frame waited
  EXPECT_TRUE(s.dropped.empty());
  s.end();
  EXPECT_EQ(s.samples.size(), 100u);
}

TEST(StreamCheck, FirstFrameWithGarbageSecondIsDroppedAndTheStreamLocksOnTheNextPair) {
  Stream s(100);
  s.feed(0x7A3B91C4u, 0x4D12);  // a false frame first (random id and timestamp)
  s.run(1000, 5, 10);
  EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{0x7A3B91C4u}));
  EXPECT_EQ(s.samples, ticks(1000, 5, 10));
}

TEST(StreamCheck, RealGapIsDeliveredOnePeriodLateAndInOrder) {
  Stream s(100);
  s.run(1000, 5, 10);    // .. 1045
  s.feed(1045 + 7 * 5);  // 6 samples lost: a whole number of periods
  EXPECT_TRUE(s.check.holding());
  EXPECT_EQ(s.samples.back(), 1045u);
  s.feed(1085);
  s.feed(1090);
  EXPECT_EQ(s.samples.size(), 13u);
  EXPECT_EQ(s.samples[10], 1080u);
  EXPECT_EQ(s.samples[11], 1085u);
  EXPECT_TRUE(s.dropped.empty());
  // A gap of over 1 s (any forward step up to 1 h: the sensor's rate error adds up).
  s.feed(1090 + 1234);
  s.feed(1090 + 1239);
  EXPECT_EQ(s.samples.back(), 1090u + 1239u);
  EXPECT_TRUE(s.dropped.empty());
}

TEST(StreamCheck, SensorResetIsAcceptedWhenTheNextFrameGoesOnFromIt) {
  Stream s(100);
  s.run(500'000, 5, 10);
  s.run(0, 5, 10);  // reset: the counter starts over at 0
  EXPECT_TRUE(s.dropped.empty());
  std::vector<std::uint32_t> want = ticks(500'000, 5, 10);
  for (std::uint32_t t : ticks(0, 5, 10)) want.push_back(t);
  EXPECT_EQ(s.samples, want);
  // A reset forward (SET_TIMESTAMP to a later count) and a new device id on the same port are the same case.
  s.run(3'000'000, 5, 3);
  s.run(3'000'015, 5, 3, 7);
  EXPECT_TRUE(s.dropped.empty());
  EXPECT_EQ(s.samples.size(), 26u);
  EXPECT_EQ(s.samples.back(), 3'000'025u);
}

TEST(StreamCheck, WrappedCounterIsAnOrdinaryStep) {
  Stream s(100);
  s.run(0xFFFFFFFFu - 22, 5, 10);  // crosses 2^32 after the 5th frame
  EXPECT_EQ(s.samples, ticks(0xFFFFFFFFu - 22, 5, 10));
  EXPECT_EQ(s.holds, 1);
  EXPECT_TRUE(s.dropped.empty());
}

TEST(StreamCheck, CorruptedTimestampIsDroppedAndTheStreamGoesOn) {
  for (const std::uint32_t bad : {1040u ^ 0x10000u, 1040u ^ 0x80000000u, 1040u ^ 0x4u, 1040u ^ 0x1u, 1039u, 1u}) {
    Stream s(100);
    s.run(1000, 5, 8);  // .. 1035
    s.feed(bad);        // instead of 1040
    s.run(1045, 5, 5);
    EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{bad})) << bad;
    std::vector<std::uint32_t> want = ticks(1000, 5, 8);
    for (std::uint32_t t : ticks(1045, 5, 5)) want.push_back(t);
    EXPECT_EQ(s.samples, want) << bad;
  }
  // Backwards by more than 1 s yet within 1 h of the next frame (continues() holds from it to the next): still dropped,
  // because the next frame goes on from the last accepted one, not from it.
  Stream s(100);
  s.run(100'000, 5, 8);
  s.feed(100'035 + 5 - 1000);
  s.run(100'045, 5, 3);
  EXPECT_EQ(s.dropped.size(), 1u);
  EXPECT_EQ(s.samples.size(), 11u);
}

TEST(StreamCheck, CorruptedSensorIdIsDroppedAndTheStreamGoesOn) {
  Stream s(100);
  s.run(1000, 5, 8);
  s.feed(1040, 1 ^ 0x100);
  s.run(1045, 5, 5);
  EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{1040}));
  EXPECT_EQ(s.samples.size(), 13u);
  EXPECT_EQ(s.samples[8], 1045u);  // the frame after the dropped one waited one period (a gap), then went on
}

TEST(StreamCheck, FalseFrameRightAfterAGapIsDroppedAndTheGapFrameKept) {
  // The corruption that made the gap (frame 1040 lost) often makes a false frame next to it: the frame after the
  // gap (1045) must not be lost to it.
  Stream s(100);
  s.run(1000, 5, 8);    // .. 1035
  s.feed(1045);         // after a gap: held
  s.feed(0x00ABCDEFu);  // a false frame: goes on from neither 1045 nor 1035
  EXPECT_TRUE(s.check.holding());
  s.run(1050, 5, 3);
  EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{0x00ABCDEFu}));
  std::vector<std::uint32_t> want = ticks(1000, 5, 8);
  for (std::uint32_t t : ticks(1045, 5, 4)) want.push_back(t);
  EXPECT_EQ(s.samples, want);
  // Two such frames in a row: the second outlier is judged the ordinary way (the gap frame gives way), so a sensor
  // reset right after a gap still goes through: the frame before the reset and the reset's first are lost.
  Stream r(100);
  r.run(1000, 5, 8);
  r.feed(1045);    // gap
  r.run(0, 5, 5);  // reset
  EXPECT_EQ(r.dropped, (std::vector<std::uint32_t>{0, 1045}));
  EXPECT_EQ(r.samples.size(), 8u + 4u);
  EXPECT_EQ(r.samples.back(), 20u);
}

TEST(StreamCheck, TwoAdjacentCorruptedFramesAreBothDropped) {
  Stream s(500);
  s.run(1000, 1, 8);
  s.feed(0x12345678u);
  s.feed(0x12345679u, 3);
  s.run(1010, 1, 5);
  EXPECT_EQ(s.dropped.size(), 2u);
  EXPECT_EQ(s.samples.size(), 13u);
  EXPECT_EQ(s.samples.back(), 1014u);
}

TEST(StreamCheck, EndOfStreamDeliversAHeldGapButDropsAHeldOutlier) {
  Stream gap(100);
  gap.run(1000, 5, 5);
  gap.feed(1100);  // after a gap: held
  gap.end();
  EXPECT_EQ(gap.samples.back(), 1100u);
  EXPECT_TRUE(gap.dropped.empty());
  EXPECT_FALSE(gap.check.holding());
  EXPECT_FALSE(gap.check.locked());  // a new stream starts over

  Stream outlier(100);
  outlier.run(1000, 5, 5);
  outlier.feed(999);  // backwards: cannot continue from the last frame
  outlier.end();
  EXPECT_EQ(outlier.samples.size(), 5u);
  EXPECT_EQ(outlier.dropped, (std::vector<std::uint32_t>{999}));

  Stream single(100);  // one frame alone: nothing confirms it
  single.feed(1000);
  single.end();
  EXPECT_TRUE(single.samples.empty());
  EXPECT_EQ(single.dropped.size(), 1u);

  Stream none(100);
  none.end();
  EXPECT_TRUE(none.samples.empty());
  EXPECT_TRUE(none.dropped.empty());
}

TEST(StreamCheck, ResetForgetsTheStream) {
  Stream s(100);
  s.run(1000, 5, 5);
  s.feed(5000);  // held
  s.check.reset();
  EXPECT_FALSE(s.check.holding());
  EXPECT_FALSE(s.check.locked());
  const std::size_t before = s.samples.size();
  s.feed(77);  // a new stream: held, then locked by the next
  EXPECT_EQ(s.samples.size(), before);
  s.feed(82);
  EXPECT_EQ(s.samples.size(), before + 2);
  EXPECT_EQ(s.samples[before], 77u);
}

TEST(StreamCheck, WrongConfiguredRateLosesAtMostSixteenFramesThenOnlyForwardStepsCount) {
  // Configured 100 Hz, the device streams 200 Hz (1 count of 2 ms is not a period): the first frames are dropped,
  // then the period is no longer required.
  Stream fast(100);
  fast.run(1000, 2, 200);
  EXPECT_FALSE(fast.check.period_required());
  EXPECT_LE(fast.dropped.size(), 16u);
  EXPECT_GE(fast.samples.size(), 200u - 16u - 1u);
  for (std::size_t i = 1; i < fast.samples.size(); ++i) EXPECT_GT(fast.samples[i], fast.samples[i - 1]);
  // The frames after the switch go at once (no more holds): at most 16 + 1 held in all.
  EXPECT_LE(fast.holds, 17);
  // Forward only: a frame backwards is still held and dropped.
  const std::size_t dropped = fast.dropped.size();
  fast.feed(1000);
  fast.feed(1000 + 2 * 200);
  EXPECT_EQ(fast.dropped.size(), dropped + 1);

  // Configured 100 Hz, the device streams 50 Hz: every step is two periods, each frame would wait one period; after
  // 16 such frames they go at once. None is lost.
  Stream slow(100);
  slow.run(1000, 10, 100);
  EXPECT_FALSE(slow.check.period_required());
  EXPECT_TRUE(slow.dropped.empty());
  EXPECT_EQ(slow.samples.size(), 100u);
  EXPECT_LE(slow.holds, 16);
}

TEST(StreamCheck, RateZeroAcceptsAnyForwardStepUpToOneSecondAtOnce) {
  Stream s(0);
  EXPECT_FALSE(s.check.period_required());
  s.run(1000, 3, 5);
  s.run(1020, 7, 5);
  s.feed(1048);  // same count twice: allowed when the rate is unknown
  EXPECT_EQ(s.samples.size(), 11u);
  EXPECT_EQ(s.holds, 1);
  s.feed(1048 + 501);  // over 1 s: held, then confirmed
  EXPECT_EQ(s.holds, 2);
  s.feed(1048 + 502);
  s.feed(1048 + 400);  // backwards: dropped
  s.feed(1048 + 503);
  EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{1448}));
  EXPECT_EQ(s.samples.size(), 14u);
}

TEST(StreamCheck, RatesThatAreNotAWholeNumberOfCountsAreOnTime) {
  // 400 Hz and 300 Hz: the count is the sample time rounded down to 2 ms, steps of 1 and 2 counts.
  for (const std::uint32_t rate : {400u, 300u, 250u, 50u, 10u, 5u}) {
    Stream s(rate);
    const int n = 1000;
    for (int k = 0; k < n; ++k) {
      const auto t = static_cast<std::uint32_t>(std::floor(static_cast<double>(k) * 500.0 / rate + 1e-9));
      s.feed(123'456 + t);
    }
    EXPECT_EQ(s.samples.size(), static_cast<std::size_t>(n)) << rate;
    EXPECT_EQ(s.holds, 1) << rate;
    EXPECT_TRUE(s.dropped.empty()) << rate;
  }
  // Above 500 Hz two samples may share a count.
  Stream khz(1000);
  for (std::uint32_t k = 0; k < 100; ++k) khz.feed(10 + k / 2);
  EXPECT_EQ(khz.samples.size(), 100u);
  EXPECT_EQ(khz.holds, 1);
}

TEST(StreamCheck, SameCountTwiceAt100HzIsNotOnTime) {
  Stream s(100);
  s.run(1000, 5, 5);
  s.feed(1020);  // a repeat of the last count: held ...
  s.feed(1025);  // ... and dropped: the next goes on from the last accepted one, not from the repeat
  EXPECT_EQ(s.dropped, (std::vector<std::uint32_t>{1020}));
  EXPECT_EQ(s.samples.size(), 6u);
}

TEST(ValuesInRange, Float32BoundsNanAndSixteenBit) {
  const lp::DataFormat f32{.mask = (1u << lp::kAccRaw) | (1u << lp::kGyrIRaw), .precision32 = true};
  const lp::DataFormat f16{.mask = (1u << lp::kAccRaw) | (1u << lp::kGyrIRaw), .precision32 = false};
  imurt::ImuSample s{};
  s.flags = imurt::kFlagAcc | imurt::kFlagGyr;
  s.acc = {0.f, 0.f, 9.81f};
  s.gyr = {0.1f, -0.2f, 0.3f};
  EXPECT_TRUE(lp::values_in_range(s, f32));
  s.acc[1] = -lp::kMaxPlausibleAccMps2;  // the bound itself is in range
  s.gyr[2] = lp::kMaxPlausibleGyrRadps;
  EXPECT_TRUE(lp::values_in_range(s, f32));
  // 16 g and 2000 deg/s (the IG1's widest ranges) are well inside.
  s.acc = {16.f * 9.80665f, 0.f, 0.f};
  s.gyr = {0.f, 2000.f * 0.0174533f, 0.f};
  EXPECT_TRUE(lp::values_in_range(s, f32));

  imurt::ImuSample big = s;
  big.acc[0] = 1e20f;  // an exponent bit flipped
  EXPECT_FALSE(lp::values_in_range(big, f32));
  EXPECT_TRUE(lp::values_in_range(big, f16));  // 16-bit values are bounded by their counts: not checked
  big = s;
  big.gyr[1] = -lp::kMaxPlausibleGyrRadps * 1.01f;
  EXPECT_FALSE(lp::values_in_range(big, f32));
  big = s;
  big.acc[2] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(lp::values_in_range(big, f32));
  big.acc[2] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(lp::values_in_range(big, f32));

  // A triad the frame does not carry is not looked at.
  imurt::ImuSample acc_only = s;
  acc_only.flags = imurt::kFlagAcc;
  acc_only.gyr[0] = 1e30f;
  EXPECT_TRUE(lp::values_in_range(acc_only, f32));
}
