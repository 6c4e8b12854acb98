// The IG1-CAN decoder on constructed frames: both modes, both precisions, the mapping, broken cycles, other frames,
// heartbeat, the time model and no allocation per frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include "alloc_counter.hpp"
#include "can_frames.hpp"
#include "imurt/can/can.hpp"

using namespace imurt;
using can::CanConfig;
using can::ChannelValues;
using can::Frame;

namespace {

constexpr Nanoseconds kT0 = 1'000'000'000'000LL;
constexpr Nanoseconds kPeriod = 10'000'000;  // 100 Hz

// acc raw (g) in channels 0-2, gyro I raw (deg/s) in 3-5, temperature in 6 (the default mapping).
ChannelValues values(int k) {
  ChannelValues v{};
  v[0] = 0.01 * k;
  v[1] = -0.02;
  v[2] = 1.0;
  v[3] = 1.5;
  v[4] = -2.25 + k;
  v[5] = 0.5;
  v[6] = 25.0;
  return v;
}

std::vector<Frame> cycles(const CanConfig& cfg, int n, int first = 0) {
  std::vector<Frame> out;
  for (int k = first; k < first + n; ++k) {
    const auto c = test::can_cycle(cfg, values(k), kT0 + k * kPeriod);
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

}  // namespace

TEST(CanIds, CanOpenAndSequentialIdsAsTheProtocolDocSays) {
  CanConfig c;
  c.node_id = 1;
  EXPECT_EQ(can::frame_id(c, 0), 0x181u);
  EXPECT_EQ(can::frame_id(c, 3), 0x481u);
  EXPECT_EQ(can::heartbeat_id(c), 0x701u);
  c.mode = can::Mode::kSequential;
  EXPECT_EQ(can::frame_id(c, 0), 0x515u);
  EXPECT_EQ(can::frame_id(c, 3), 0x518u);
  c.start_id = 0x100;
  c.node_id = 5;
  EXPECT_EQ(can::frame_index(c, 0x107, 5), 2);
  EXPECT_EQ(can::frame_index(c, 0x109, 5), -1);
}

TEST(CanCodes, TableOfSection5) {
  EXPECT_EQ(can::code_info(0).output, -1);
  EXPECT_EQ(can::code_info(1).output, lpbus::kAccRaw);
  EXPECT_EQ(can::code_info(6).output, lpbus::kAccCalibrated);
  EXPECT_EQ(can::code_info(6).component, 2);
  EXPECT_EQ(can::code_info(24).output, lpbus::kGyrIIAlignCalibrated);
  EXPECT_EQ(can::code_info(34).output, lpbus::kQuaternion);
  EXPECT_EQ(can::code_info(37).component, 3);
  EXPECT_EQ(can::code_info(44).output, lpbus::kPressure);
  EXPECT_EQ(can::code_info(45).output, lpbus::kTemperature);
  EXPECT_EQ(can::code_info(46).output, -1);
  EXPECT_EQ(can::code_name(35), "quaternion x");
  const can::Scales16 s = can::default_scales16(can::GyroUnit::kDeg);
  EXPECT_EQ(s[lpbus::kAccRaw], 1000.f);
  EXPECT_EQ(s[lpbus::kAngularVelocity], 100.f);
  EXPECT_EQ(s[lpbus::kQuaternion], 10000.f);
  EXPECT_EQ(s[lpbus::kTemperature], 100.f);
}

TEST(CanFeeds, CalibratedBeforeRawAndOnlyWholeTriads) {
  CanConfig c;
  c.mapping = {1, 2, 3, 4, 5, 6, 7, 8, 9, 19, 20};  // acc raw + calibrated, gyro I raw, align-cal x,y only
  const can::Feeds f = can::derive_feeds(c);
  EXPECT_EQ(f.acc, lpbus::kAccCalibrated);
  EXPECT_EQ(f.acc_channel[0], 3);
  EXPECT_EQ(f.gyr, lpbus::kGyrIRaw);
  EXPECT_EQ(can::describe_feeds(c), "acc: acc calibrated (channels 4,5,6), gyro: gyro I raw (channels 7,8,9)");
  c.precision = can::Precision::k32;  // channels 9.. do not travel: gyro I raw z is gone
  c.mapping = {1, 2, 3, 7, 8, 0, 0, 0, 9};
  EXPECT_EQ(can::derive_feeds(c).gyr, -1);
  EXPECT_FALSE(can::validate(c));
}

class CanModes : public ::testing::TestWithParam<std::tuple<can::Mode, can::Precision>> {};

TEST_P(CanModes, EveryCycleOnceInOrderWithTheSentValues) {
  CanConfig c;
  c.mode = std::get<0>(GetParam());
  c.precision = std::get<1>(GetParam());
  c.node_id = 7;
  ASSERT_TRUE(can::validate(c));
  can::Decoder d(c);
  const std::vector<ImuSample> s = test::decode_all(d, cycles(c, 50));
  ASSERT_EQ(s.size(), 50u);
  const bool b16 = c.precision == can::Precision::k16;
  for (int k = 0; k < 50; ++k) {
    const ImuSample& x = s[static_cast<std::size_t>(k)];
    EXPECT_EQ(x.sequence, static_cast<std::uint32_t>(k));
    EXPECT_EQ(x.flags & (kFlagAcc | kFlagGyr), kFlagAcc | kFlagGyr);
    EXPECT_EQ((x.flags & kFlagRawCounts) != 0, b16);
    EXPECT_NEAR(x.acc[0], 0.01 * k * kStandardGravity, 1e-5);
    EXPECT_NEAR(x.acc[2], kStandardGravity, 1e-5);
    EXPECT_NEAR(x.gyr[1], (-2.25 + k) * kDegToRad, b16 ? 1e-3 : 1e-6);
    if (b16) {
      EXPECT_EQ(x.acc_counts[2], 1000);
      EXPECT_EQ(x.gyr_counts[0], 15);  // 1.5 deg/s at 10 counts per deg/s (LPBUS gyro raw, degrees)
    }
    EXPECT_EQ(x.host_time_ns, kT0 + k * kPeriod + 300'000);
    EXPECT_LE(x.sensor_time_ns, x.host_time_ns);
    if (k > 0) {
      EXPECT_GT(x.sensor_time_ns, s[static_cast<std::size_t>(k - 1)].sensor_time_ns);
    }
  }
  EXPECT_EQ(d.counters().samples, 50u);
  EXPECT_EQ(d.counters().incomplete_cycles, 0u);
  EXPECT_EQ(d.counters().gaps, 0u);
  EXPECT_EQ(d.counters().frames, 200u);
}

INSTANTIATE_TEST_SUITE_P(All, CanModes,
                         ::testing::Combine(::testing::Values(can::Mode::kCanOpen, can::Mode::kSequential),
                                            ::testing::Values(can::Precision::k16, can::Precision::k32)));

TEST(CanDecoder, FixedFrameBytesDecodeAsDocumented) {
  // 16-bit, CANopen node 1: TPDO1 carries channels 1-4 (acc raw x,y,z, gyro I raw x) as int16 LE.
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> f(4);
  for (int j = 0; j < 4; ++j) {
    f[static_cast<std::size_t>(j)].id = 0x181u + 0x100u * static_cast<std::uint32_t>(j);
    f[static_cast<std::size_t>(j)].len = 8;
  }
  f[0].data = {0xE8, 0x03, 0x18, 0xFC, 0x00, 0x00, 0x64, 0x00};  // 1000, -1000, 0, 100
  const std::vector<ImuSample> s = test::decode_all(d, f);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_FLOAT_EQ(s[0].acc[0], static_cast<float>(kStandardGravity));
  EXPECT_FLOAT_EQ(s[0].acc[1], static_cast<float>(-kStandardGravity));
  EXPECT_FLOAT_EQ(s[0].gyr[0], static_cast<float>(10.0 * kDegToRad));
  EXPECT_EQ(s[0].acc_counts[1], -1000);
}

TEST(CanDecoder, MissingOrOutOfOrderFramesGiveNoSampleAndAreCounted) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> f = cycles(c, 6);
  // cycle 1 loses frame 2; cycle 3 has frames 1 and 2 swapped; cycle 5 loses its last frame (seen at cycle 6's start)
  std::vector<Frame> in;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::size_t k = i / 4, j = i % 4;
    if (k == 1 && j == 2) continue;
    if (k == 3 && j == 1) continue;
    in.push_back(f[i]);
    if (k == 3 && j == 2) in.push_back(f[i - 1]);
    if (k == 5 && j == 3) in.pop_back();
  }
  const std::vector<Frame> more = cycles(c, 1, 6);
  in.insert(in.end(), more.begin(), more.end());
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 4u);  // cycles 0, 2, 4, 6
  EXPECT_EQ(d.counters().incomplete_cycles, 3u);
  EXPECT_EQ(d.counters().out_of_order, 1u);
  EXPECT_EQ(s[1].sequence, 2u);
  EXPECT_EQ(s[3].sequence, 6u);
  EXPECT_TRUE(s[1].flags & kFlagGapBefore);
  EXPECT_EQ(d.counters().samples_missing, 3u);
  // never mixed: every sample carries the values of one cycle (acc x = 0.01 k g)
  for (const ImuSample& x : s) EXPECT_NEAR(x.acc[0], 0.01 * x.sequence * kStandardGravity, 1e-5);
}

TEST(CanDecoder, WholeCyclesLostAreSeenFromTheReceiveTimes) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> in = cycles(c, 3);
  const std::vector<Frame> later = cycles(c, 3, 6);  // cycles 3..5 never arrived
  in.insert(in.end(), later.begin(), later.end());
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 6u);
  EXPECT_EQ(s[3].sequence, 6u);
  EXPECT_TRUE(s[3].flags & kFlagGapBefore);
  EXPECT_EQ(d.counters().samples_missing, 3u);
  EXPECT_EQ(d.counters().incomplete_cycles, 0u);
}

TEST(CanDecoder, ABrokenCycleIsAGapWhateverTheReceiveTimesSay) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> in = cycles(c, 3);
  std::vector<Frame> broken = cycles(c, 1, 3);
  broken.pop_back();  // cycle 3 loses its last frame
  std::vector<Frame> next = cycles(c, 1, 4);
  for (Frame& f : broken) f.rx_time_ns = kT0 + 2 * kPeriod;  // the adapter delivered them in one burst, or a log
  for (Frame& f : next) f.rx_time_ns = kT0 + 1 * kPeriod;    // merged from two sources steps back
  in.insert(in.end(), broken.begin(), broken.end());
  in.insert(in.end(), next.begin(), next.end());
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[3].sequence, 4u);
  EXPECT_TRUE(s[3].flags & kFlagGapBefore);
  EXPECT_EQ(d.counters().gaps, 1u);
  EXPECT_EQ(d.counters().samples_missing, 1u);
}

TEST(CanDecoder, NonFiniteFloatsAreDroppedCountedAndLeaveAGap) {
  CanConfig c;
  c.precision = can::Precision::k32;
  can::Decoder d(c);
  std::vector<Frame> in;
  for (int k = 0; k < 4; ++k) {
    ChannelValues v = values(k);
    if (k == 1) v[4] = std::numeric_limits<double>::quiet_NaN();
    if (k == 2) v[0] = 3e38;  // finite float32 g, inf once in m/s^2
    const auto cyc = test::can_cycle(c, v, kT0 + k * kPeriod);
    in.insert(in.end(), cyc.begin(), cyc.end());
  }
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(d.counters().non_finite, 2u);
  EXPECT_EQ(s[1].sequence, 3u);
  EXPECT_TRUE(s[1].flags & kFlagGapBefore);
  EXPECT_EQ(d.counters().samples_missing, 2u);
}

TEST(CanDecoder, ReceiveTimesHoursApartRestartTheMappingInsteadOfAGapOfMillions) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> in = cycles(c, 2);
  std::vector<Frame> later = cycles(c, 2, 2);
  for (Frame& f : later) f.rx_time_ns += 30LL * 365 * 86400 * 1'000'000'000LL;  // 30 years on (a corrupt log)
  in.insert(in.end(), later.begin(), later.end());
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[2].sequence, 2u);
  EXPECT_TRUE(s[2].flags & kFlagSensorReset);
  EXPECT_EQ(d.counters().time_jumps, 1u);
  EXPECT_GT(s[2].sensor_time_ns, s[1].sensor_time_ns);
  EXPECT_GT(s[3].sensor_time_ns, s[2].sensor_time_ns);
}

TEST(CanDecoder, StartingMidCycleIsNotAFault) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> in = cycles(c, 3);
  in.erase(in.begin(), in.begin() + 2);
  EXPECT_EQ(test::decode_all(d, in).size(), 2u);
  EXPECT_EQ(d.counters().incomplete_cycles, 0u);
}

TEST(CanDecoder, OtherFramesAreCountedAndIgnored) {
  CanConfig c;
  c.node_id = 3;
  can::Decoder d(c);
  const std::vector<Frame> mine = cycles(c, 2);
  CanConfig other = c;
  other.node_id = 4;
  const std::vector<Frame> theirs = cycles(other, 1);
  std::vector<Frame> in;
  in.insert(in.end(), mine.begin(), mine.begin() + 2);
  in.insert(in.end(), theirs.begin(), theirs.end());  // a foreign node between our frames
  Frame ext = mine[2];
  ext.ext = true;
  in.push_back(ext);
  Frame rtr = mine[2];
  rtr.rtr = true;
  rtr.len = 0;
  in.push_back(rtr);
  Frame err;
  err.err = true;
  err.id = can::kErrBusOff | can::kErrController;
  err.len = 8;
  err.data[1] = can::kCtrlTxPassive;
  in.push_back(err);
  Frame odd;
  odd.id = 0x123;
  odd.len = 2;
  in.push_back(odd);
  in.push_back(can::heartbeat_frame(other));
  in.push_back(can::heartbeat_frame(c, 0x7F));
  in.push_back(can::heartbeat_frame(c));
  in.insert(in.end(), mine.begin() + 2, mine.end());
  const std::vector<ImuSample> s = test::decode_all(d, in);
  ASSERT_EQ(s.size(), 2u);
  const can::DecoderCounters& k = d.counters();
  EXPECT_EQ(k.foreign_node, 5u);
  EXPECT_EQ(k.extended, 1u);
  EXPECT_EQ(k.remote, 1u);
  EXPECT_EQ(k.error_frames, 1u);
  EXPECT_EQ(k.err_bus_off, 1u);
  EXPECT_EQ(k.err_passive, 1u);
  EXPECT_EQ(k.other_id, 1u);
  EXPECT_EQ(k.heartbeats, 2u);
  EXPECT_EQ(k.heartbeat_changes, 1u);
  EXPECT_EQ(k.incomplete_cycles, 0u);
  EXPECT_TRUE(d.heartbeat().seen);
  EXPECT_EQ(d.heartbeat().state, can::kNmtOperational);
  std::uint64_t sum = 0;
  for_each_counter(k, [&](const CounterInfo& info, std::uint64_t v) {
    if (info.name == "foreign_node" || info.name == "extended" || info.name == "remote" ||
        info.name == "error_frames" || info.name == "other_id" || info.name == "heartbeats" ||
        info.name == "cycle_frames" || info.name == "bad_length")
      sum += v;
  });
  EXPECT_EQ(sum, k.frames);
}

TEST(CanDecoder, ShortFrameBreaksTheCycle) {
  CanConfig c;
  can::Decoder d(c);
  std::vector<Frame> in = cycles(c, 2);
  in[1].len = 6;
  EXPECT_EQ(test::decode_all(d, in).size(), 1u);
  EXPECT_EQ(d.counters().bad_length, 1u);
  EXPECT_EQ(d.counters().incomplete_cycles, 1u);
}

TEST(CanDecoder, ScalesAndRadiansAreApplied) {
  CanConfig c;
  c.gyro_unit = can::GyroUnit::kRad;
  c.scales16 = can::default_scales16(can::GyroUnit::kRad);
  ASSERT_TRUE(can::parse_scales("acc=2000,gyro_i_raw=1000", c.scales16));
  can::Decoder d(c);
  ChannelValues v = values(0);
  v[3] = 0.123;  // rad/s
  const auto f = test::can_cycle(c, v, kT0);
  const std::vector<ImuSample> s = test::decode_all(d, {f.begin(), f.end()});
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].gyr_counts[0], 123);
  EXPECT_FLOAT_EQ(s[0].gyr[0], 0.123f);
  EXPECT_EQ(s[0].acc_counts[2], 2000);
  EXPECT_EQ(can::fed_scales(c).acc, 2000.0);
  EXPECT_EQ(can::fed_scales(c).gyr, 1000.0);
}

TEST(CanConfigText, BadValuesAreRefusedNamingTheFlag) {
  CanConfig c;
  c.node_id = 0;
  EXPECT_NE(can::validate(c).error().message.find("--can-node-id 0: expected 1..127"), std::string::npos);
  c.node_id = 1;
  c.mode = can::Mode::kSequential;
  c.start_id = 0x7FD;
  EXPECT_NE(can::validate(c).error().message.find("--can-start-id"), std::string::npos);
  auto m = can::parse_mapping("1,2,3,46");
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("channel 4 '46': expected an IG1 code 0..45"), std::string::npos);
  EXPECT_FALSE(can::parse_mapping("1,,3"));
  EXPECT_FALSE(can::parse_mapping("1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17"));
  m = can::parse_mapping("4,5,6");
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)[2], 6);
  EXPECT_EQ((*m)[3], 0);
  can::Scales16 s = can::default_scales16(can::GyroUnit::kDeg);
  EXPECT_FALSE(can::parse_scales("acc=nan", s));
  EXPECT_FALSE(can::parse_scales("acc=-1", s));
  EXPECT_FALSE(can::parse_scales("spin=3", s));
  EXPECT_EQ(s[lpbus::kAccRaw], 1000.f);  // unchanged after a refusal
}

TEST(CanDecoder, FeedAllocatesNothing) {
  CanConfig c;
  can::Decoder d(c);
  const std::vector<Frame> in = cycles(c, 200);
  ImuSample s;
  std::uint64_t n = 0;
  const test::alloc::Counts before = test::alloc::snapshot();
  {
    test::alloc::CountOnThisThread count;
    for (const Frame& f : in) n += d.feed(f, s) ? 1 : 0;
  }
  EXPECT_EQ((test::alloc::snapshot() - before).allocs, 0u);
  EXPECT_EQ(n, 200u);
  {  // positive control: the counter sees allocations on this thread
    test::alloc::CountOnThisThread count;
    std::vector<int>* v = new std::vector<int>(3);
    delete v;
  }
  EXPECT_GT((test::alloc::snapshot() - before).allocs, 0u);
}
