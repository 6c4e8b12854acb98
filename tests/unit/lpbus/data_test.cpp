// IMU data frames: sizes, 32-bit and 16-bit decoding, units, to_sample, tick unwrapping.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;
using Bytes = std::vector<std::uint8_t>;

namespace {

void put_u32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_f32(Bytes& b, float v) {
  put_u32(b, std::bit_cast<std::uint32_t>(v));
}
void put_i16(Bytes& b, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  b.push_back(static_cast<std::uint8_t>(u & 0xFF));
  b.push_back(static_cast<std::uint8_t>(u >> 8));
}

constexpr int kN = lp::kOutputCount;

// Distinct known value of component c of output bit.
float known(int bit, int c) {
  return static_cast<float>(bit) * 1.5f + static_cast<float>(c) * 0.25f - 7.f;
}

}  // namespace

TEST(LpbusData, PayloadSizes) {
  EXPECT_EQ(lp::data_payload_size({.mask = 0x11BAB, .precision32 = true}), 120u);
  EXPECT_EQ(lp::data_payload_size({.mask = lp::kValidMask, .precision32 = true}), 188u);
  EXPECT_EQ(lp::data_payload_size({.mask = lp::kValidMask, .precision32 = false}), 96u);
  EXPECT_EQ(lp::data_payload_size({.mask = 0, .precision32 = false}), 4u);
  EXPECT_EQ(lp::data_payload_size({.mask = 1u << lp::kQuaternion, .precision32 = true}), 20u);
  EXPECT_EQ(lp::data_payload_size({.mask = 1u << lp::kTemperature, .precision32 = false}), 6u);
  // Bits above 16 name no output.
  EXPECT_EQ(lp::data_payload_size({.mask = 0xFFFE0000u, .precision32 = true}), 4u);
}

// Each output bit alone, 32-bit: a hand-built payload decodes to the known values in the right slot.
TEST(LpbusData, Decode32EachBitAlone) {
  for (int bit = 0; bit < kN; ++bit) {
    SCOPED_TRACE(bit);
    const lp::DataFormat fmt{.mask = 1u << bit, .precision32 = true};
    Bytes p;
    put_u32(p, 0xA1B2C3D4u);
    for (int c = 0; c < lp::output_components(bit); ++c) put_f32(p, known(bit, c));
    lp::ImuData d{};
    ASSERT_TRUE(lp::decode_data(p, fmt, d));
    EXPECT_EQ(d.timestamp_ticks, 0xA1B2C3D4u);
    EXPECT_EQ(d.present, 1u << bit);
    for (int c = 0; c < lp::output_components(bit); ++c) {
      EXPECT_EQ(d.value[static_cast<std::size_t>(bit)][static_cast<std::size_t>(c)], known(bit, c));
    }
    // Wrong sizes are refused.
    p.push_back(0);
    EXPECT_FALSE(lp::decode_data(p, fmt, d));
    p.resize(p.size() - 2);
    EXPECT_FALSE(lp::decode_data(p, fmt, d));
  }
}

// All outputs together, ascending bit order, 32-bit; the quaternion carries 4 components w, x, y, z.
TEST(LpbusData, Decode32AllOutputsInOrder) {
  const lp::DataFormat fmt{.mask = lp::kValidMask, .precision32 = true};
  Bytes p;
  put_u32(p, 12345);
  for (int bit = 0; bit < kN; ++bit) {
    for (int c = 0; c < lp::output_components(bit); ++c) put_f32(p, known(bit, c));
  }
  ASSERT_EQ(p.size(), 188u);
  lp::ImuData d{};
  ASSERT_TRUE(lp::decode_data(p, fmt, d));
  for (int bit = 0; bit < kN; ++bit) {
    for (int c = 0; c < lp::output_components(bit); ++c) {
      EXPECT_EQ(d.value[static_cast<std::size_t>(bit)][static_cast<std::size_t>(c)], known(bit, c)) << bit << "," << c;
    }
  }
  EXPECT_EQ(d.value[lp::kQuaternion][3], known(lp::kQuaternion, 3));
}

TEST(LpbusData, Scale16Table) {
  const lp::DataFormat deg{.radians = false};
  const lp::DataFormat rad{.radians = true};
  const lp::DataFormat rad1000{.radians = true, .gyr_i_rad_scale16 = 1000.f};
  EXPECT_EQ(lp::scale16(lp::kAccRaw, deg), 1000.f);
  EXPECT_EQ(lp::scale16(lp::kAccCalibrated, deg), 1000.f);
  for (int b : {2, 3, 4, 5, 6, 7}) EXPECT_EQ(lp::scale16(b, deg), 10.f) << b;
  for (int b : {2, 4, 6}) {
    EXPECT_EQ(lp::scale16(b, rad), 100.f) << b;
    EXPECT_EQ(lp::scale16(b, rad1000), 1000.f) << b;
  }
  for (int b : {3, 5, 7}) {
    EXPECT_EQ(lp::scale16(b, rad), 100.f) << b;
    EXPECT_EQ(lp::scale16(b, rad1000), 100.f) << b;  // the setting is for gyro I only
  }
  EXPECT_EQ(lp::scale16(lp::kMagRaw, deg), 100.f);
  EXPECT_EQ(lp::scale16(lp::kMagCalibrated, deg), 100.f);
  EXPECT_EQ(lp::scale16(lp::kAngularVelocity, deg), 100.f);
  EXPECT_EQ(lp::scale16(lp::kAngularVelocity, rad), 100.f);
  EXPECT_EQ(lp::scale16(lp::kQuaternion, deg), 10000.f);
  EXPECT_EQ(lp::scale16(lp::kEuler, deg), 100.f);
  EXPECT_EQ(lp::scale16(lp::kEuler, rad), 10000.f);
  EXPECT_EQ(lp::scale16(lp::kLinearAcc, deg), 1000.f);
  EXPECT_EQ(lp::scale16(lp::kPressure, deg), 100.f);
  EXPECT_EQ(lp::scale16(lp::kAltitude, deg), 10.f);
  EXPECT_EQ(lp::scale16(lp::kTemperature, deg), 100.f);
}

// Every output, 16-bit, degrees and radians: value = int16 / scale, raw counts kept, timestamp stays 32-bit.
TEST(LpbusData, Decode16AllOutputs) {
  for (bool radians : {false, true}) {
    SCOPED_TRACE(radians);
    const lp::DataFormat fmt{.mask = lp::kValidMask, .precision32 = false, .radians = radians};
    Bytes p;
    put_u32(p, 0xFFFFFFF0u);
    auto count = [](int bit, int c) { return static_cast<std::int16_t>(-32768 + bit * 3001 + c * 977); };
    for (int bit = 0; bit < kN; ++bit) {
      for (int c = 0; c < lp::output_components(bit); ++c) put_i16(p, count(bit, c));
    }
    ASSERT_EQ(p.size(), 96u);
    lp::ImuData d{};
    ASSERT_TRUE(lp::decode_data(p, fmt, d));
    EXPECT_EQ(d.timestamp_ticks, 0xFFFFFFF0u);
    for (int bit = 0; bit < kN; ++bit) {
      for (int c = 0; c < lp::output_components(bit); ++c) {
        const auto b = static_cast<std::size_t>(bit);
        const auto k = static_cast<std::size_t>(c);
        EXPECT_EQ(d.raw16[b][k], count(bit, c));
        EXPECT_FLOAT_EQ(d.value[b][k], static_cast<float>(count(bit, c)) / lp::scale16(bit, fmt)) << bit;
      }
    }
  }
}

TEST(LpbusData, Decode16KnownPhysicalValues) {
  // acc raw 1 g on z, gyro I 12.3 deg/s on x, quaternion identity, temperature 25.5 degC.
  const std::uint32_t mask =
      (1u << lp::kAccRaw) | (1u << lp::kGyrIRaw) | (1u << lp::kQuaternion) | (1u << lp::kTemperature);
  const lp::DataFormat fmt{.mask = mask, .precision32 = false};
  Bytes p;
  put_u32(p, 500);
  for (int v : {0, 0, 1000}) put_i16(p, static_cast<std::int16_t>(v));
  for (int v : {123, -5, 0}) put_i16(p, static_cast<std::int16_t>(v));
  for (int v : {10000, 0, 0, 0}) put_i16(p, static_cast<std::int16_t>(v));
  put_i16(p, 2550);
  lp::ImuData d{};
  ASSERT_TRUE(lp::decode_data(p, fmt, d));
  EXPECT_FLOAT_EQ(d.value[lp::kAccRaw][2], 1.f);
  EXPECT_FLOAT_EQ(d.value[lp::kGyrIRaw][0], 12.3f);
  EXPECT_FLOAT_EQ(d.value[lp::kGyrIRaw][1], -0.5f);
  EXPECT_FLOAT_EQ(d.value[lp::kQuaternion][0], 1.f);
  EXPECT_FLOAT_EQ(d.value[lp::kTemperature][0], 25.5f);

  imurt::ImuSample s{};
  lp::to_sample(d, fmt, lp::GyroSource::kAuto, s);
  EXPECT_EQ(s.sensor_ticks, 500u);
  EXPECT_FLOAT_EQ(s.acc[2], static_cast<float>(imurt::kStandardGravity));
  EXPECT_FLOAT_EQ(s.gyr[0], static_cast<float>(12.3 * imurt::kDegToRad));
  EXPECT_EQ(s.acc_counts[2], 1000);
  EXPECT_EQ(s.gyr_counts[0], 123);
  EXPECT_EQ(s.gyr_counts[1], -5);
  EXPECT_EQ(s.flags, imurt::kFlagAcc | imurt::kFlagGyr | imurt::kFlagRawCounts);
}

TEST(LpbusData, EncodeDecodeRoundTrip32And16) {
  for (bool p32 : {true, false}) {
    for (bool radians : {false, true}) {
      const lp::DataFormat fmt{.mask = lp::kValidMask, .precision32 = p32, .radians = radians};
      lp::ImuData in{};
      in.timestamp_ticks = 987654321;
      for (int bit = 0; bit < kN; ++bit) {
        for (int c = 0; c < lp::output_components(bit); ++c) {
          in.value[static_cast<std::size_t>(bit)][static_cast<std::size_t>(c)] = known(bit, c) * 0.1f;
        }
      }
      std::array<std::uint8_t, lp::kMaxEncodedFrame> buf{};
      const std::size_t n = lp::encode_data_frame(3, in, fmt, buf);
      ASSERT_EQ(n, lp::frame_size(lp::data_payload_size(fmt)));
      lp::Parser parser;
      int frames = 0;
      parser.feed(std::span<const std::uint8_t>(buf.data(), n), 0, [&](const lp::Frame& f) {
        ++frames;
        EXPECT_EQ(f.sensor_id, 3);
        EXPECT_EQ(f.command, 9);
        lp::ImuData out{};
        ASSERT_TRUE(lp::decode_data(f.payload, fmt, out));
        EXPECT_EQ(out.timestamp_ticks, in.timestamp_ticks);
        for (int bit = 0; bit < kN; ++bit) {
          for (int c = 0; c < lp::output_components(bit); ++c) {
            const float v = in.value[static_cast<std::size_t>(bit)][static_cast<std::size_t>(c)];
            const float got = out.value[static_cast<std::size_t>(bit)][static_cast<std::size_t>(c)];
            if (p32) {
              EXPECT_EQ(got, v);
            } else {
              EXPECT_NEAR(got, v, 0.5f / lp::scale16(bit, fmt) + 1e-6f) << bit;  // rounding to nearest count
            }
          }
        }
      });
      EXPECT_EQ(frames, 1);
    }
  }
}

TEST(LpbusData, Encode16SaturatesAndRounds) {
  const lp::DataFormat fmt{.mask = (1u << lp::kAccRaw) | (1u << lp::kGyrIIRaw), .precision32 = false};
  lp::ImuData in{};
  in.value[lp::kAccRaw] = {40.f, -40.f, 0.0016f};  // 40 g * 1000 > 32767
  in.value[lp::kGyrIIRaw] = {-0.04f, 3276.7f, std::nanf("")};
  std::array<std::uint8_t, 64> buf{};
  ASSERT_EQ(lp::encode_data(in, fmt, buf), 16u);
  lp::ImuData out{};
  ASSERT_TRUE(lp::decode_data(std::span<const std::uint8_t>(buf.data(), 16), fmt, out));
  EXPECT_EQ(out.raw16[lp::kAccRaw][0], 32767);
  EXPECT_EQ(out.raw16[lp::kAccRaw][1], -32768);
  EXPECT_EQ(out.raw16[lp::kAccRaw][2], 2);
  EXPECT_EQ(out.raw16[lp::kGyrIIRaw][0], 0);  // -0.4 rounds to 0
  EXPECT_EQ(out.raw16[lp::kGyrIIRaw][1], 32767);
  EXPECT_EQ(out.raw16[lp::kGyrIIRaw][2], 0);  // NaN has no count
  // Too small an output buffer.
  std::array<std::uint8_t, 15> small{};
  EXPECT_EQ(lp::encode_data(in, fmt, small), 0u);
}

TEST(LpbusData, ToSampleGyroSourceAndUnits) {
  lp::ImuData d{};
  d.present = (1u << lp::kAccRaw) | (1u << lp::kGyrIRaw) | (1u << lp::kGyrIIRaw);
  d.value[lp::kAccRaw] = {0.5f, -1.f, 2.f};
  d.value[lp::kGyrIRaw] = {90.f, 0.f, -180.f};
  d.value[lp::kGyrIIRaw] = {1.f, 2.f, 3.f};
  d.timestamp_ticks = 42;
  const lp::DataFormat deg{.mask = d.present, .precision32 = true, .radians = false};
  const lp::DataFormat rad{.mask = d.present, .precision32 = true, .radians = true};

  imurt::ImuSample s{};
  s.flags = imurt::kFlagGapBefore;  // not the codec's: kept
  s.sequence = 99;
  s.host_time_ns = 1234;
  lp::to_sample(d, deg, lp::GyroSource::kAuto, s);
  EXPECT_EQ(s.flags, imurt::kFlagGapBefore | imurt::kFlagAcc | imurt::kFlagGyr);
  EXPECT_EQ(s.sequence, 99u);
  EXPECT_EQ(s.host_time_ns, 1234);
  EXPECT_FLOAT_EQ(s.acc[0], static_cast<float>(0.5 * imurt::kStandardGravity));
  EXPECT_FLOAT_EQ(s.acc[1], static_cast<float>(-imurt::kStandardGravity));
  EXPECT_FLOAT_EQ(s.gyr[0], static_cast<float>(imurt::kPi / 2));
  EXPECT_FLOAT_EQ(s.gyr[2], static_cast<float>(-imurt::kPi));
  EXPECT_EQ(s.acc_counts, (std::array<std::int16_t, 3>{}));

  lp::to_sample(d, rad, lp::GyroSource::kGyrII, s);
  EXPECT_EQ(s.flags, imurt::kFlagGapBefore | imurt::kFlagAcc | imurt::kFlagGyr | imurt::kFlagGyrII);
  EXPECT_FLOAT_EQ(s.gyr[0], 1.f);
  EXPECT_FLOAT_EQ(s.gyr[2], 3.f);

  lp::to_sample(d, rad, lp::GyroSource::kGyrI, s);
  EXPECT_FLOAT_EQ(s.gyr[0], 90.f);  // radians: no conversion
  EXPECT_EQ(s.flags & imurt::kFlagGyrII, 0u);

  // Only gyro II present: auto falls back to it; asking for gyro I gives no gyro at all.
  d.present = (1u << lp::kGyrIIRaw);
  lp::to_sample(d, deg, lp::GyroSource::kAuto, s);
  EXPECT_EQ(s.flags, imurt::kFlagGapBefore | imurt::kFlagGyr | imurt::kFlagGyrII);
  EXPECT_FLOAT_EQ(s.gyr[1], static_cast<float>(2.0 * imurt::kDegToRad));
  EXPECT_EQ(s.acc, (std::array<float, 3>{}));
  lp::to_sample(d, deg, lp::GyroSource::kGyrI, s);
  EXPECT_EQ(s.flags, imurt::kFlagGapBefore);
  EXPECT_EQ(s.gyr, (std::array<float, 3>{}));
}

TEST(LpbusData, ToSampleGyrIRadScaleSetting) {
  const std::uint32_t mask = 1u << lp::kGyrIRaw;
  Bytes p;
  put_u32(p, 1);
  for (int v : {1000, -2000, 31415}) put_i16(p, static_cast<std::int16_t>(v));
  for (float scale : {100.f, 1000.f}) {
    const lp::DataFormat fmt{.mask = mask, .precision32 = false, .radians = true, .gyr_i_rad_scale16 = scale};
    lp::ImuData d{};
    ASSERT_TRUE(lp::decode_data(p, fmt, d));
    imurt::ImuSample s{};
    lp::to_sample(d, fmt, lp::GyroSource::kAuto, s);
    EXPECT_FLOAT_EQ(s.gyr[0], 1000.f / scale);
    EXPECT_FLOAT_EQ(s.gyr[2], 31415.f / scale);
    EXPECT_EQ(s.gyr_counts[1], -2000);
  }
}

TEST(LpbusTicks, NormalStepsAndWraparound) {
  lp::TickUnwrapper u;
  auto r = u.update(0xFFFFFFFEu);
  EXPECT_TRUE(r.first);
  EXPECT_EQ(r.ticks, 0xFFFFFFFEll);
  r = u.update(0xFFFFFFFFu);
  EXPECT_EQ(r.step, 1);
  r = u.update(0x00000000u);  // wrap
  EXPECT_FALSE(r.reset);
  EXPECT_EQ(r.step, 1);
  EXPECT_EQ(r.ticks, 0x100000000ll);
  r = u.update(0x00000005u);  // 5 ticks later (4 samples missing: the caller sees step 5)
  EXPECT_EQ(r.step, 5);
  EXPECT_EQ(r.ticks, 0x100000005ll);
  EXPECT_EQ(u.resets(), 0u);
  // Many wraps: 3 full cycles in steps of 2^30.
  lp::TickUnwrapper w(500, 1u << 31);
  w.update(0);
  std::uint32_t raw = 0;
  for (int i = 0; i < 12; ++i) {
    raw += 1u << 30;
    r = w.update(raw);
    ASSERT_FALSE(r.reset);
  }
  EXPECT_EQ(r.ticks, 12ll << 30);
}

TEST(LpbusTicks, ResetDetection) {
  lp::TickUnwrapper u;
  u.update(100000);
  u.update(100001);
  auto r = u.update(0);  // sensor reset: counter restarts
  EXPECT_TRUE(r.reset);
  EXPECT_EQ(r.ticks, 100002);  // continues monotonically
  EXPECT_EQ(u.resets(), 1u);
  r = u.update(1);
  EXPECT_FALSE(r.reset);
  EXPECT_EQ(r.ticks, 100003);
  // A reset from a high count looks like a huge forward step modulo 2^32: also a reset.
  lp::TickUnwrapper h;
  h.update(3'000'000'000u);
  r = h.update(0);
  EXPECT_TRUE(r.reset);
  EXPECT_EQ(h.resets(), 1u);
  // A small backwards step is out of order, not a reset, and does not move the ticks.
  lp::TickUnwrapper o;
  o.update(1000);
  r = o.update(990);
  EXPECT_TRUE(r.out_of_order);
  EXPECT_FALSE(r.reset);
  EXPECT_EQ(r.ticks, 1000);
  r = o.update(1001);
  EXPECT_EQ(r.step, 1);
  EXPECT_EQ(r.ticks, 1001);
  // Equal value: step 0 (duplicate), not a reset.
  r = o.update(1001);
  EXPECT_EQ(r.step, 0);
  EXPECT_FALSE(r.reset);
  o.clear();
  EXPECT_TRUE(o.update(5).first);
}

// After an interruption (the session reconnected or reconfigured) a counter that restarted after running less
// than 1 s is a reset, not 0.3 s of "out of order" frames stuck at one time (the fault matrix's unplug x100).
TEST(LpbusTicks, AfterAnInterruptionAnyStepBackIsAReset) {
  lp::TickUnwrapper u;
  u.interrupted();  // before any value: nothing to compare, the first value is just the first
  EXPECT_TRUE(u.update(0).first);
  for (std::uint32_t t = 1; t <= 150; ++t) u.update(t);  // 0.3 s of counts
  auto r = u.update(3);                                  // a small step back, no interruption: out of order
  EXPECT_TRUE(r.out_of_order);
  u.interrupted();
  r = u.update(2);  // the same step back after an interruption: the device restarted
  EXPECT_TRUE(r.reset);
  EXPECT_EQ(r.ticks, 151);
  EXPECT_EQ(u.resets(), 1u);
  r = u.update(1);  // the flag held for one value only
  EXPECT_TRUE(r.out_of_order);
  EXPECT_FALSE(r.reset);
  u.interrupted();
  r = u.update(400);  // ahead after an interruption (the counter ran on): a normal step
  EXPECT_FALSE(r.reset);
  EXPECT_EQ(r.step, 398);
}

TEST(LpbusTicks, ResetCanAdvanceByTheLastStep) {
  lp::TickUnwrapper u(500, 1'800'000, lp::TickUnwrapper::ResetStep::kLastStep);
  auto r = u.update(2'000'000);
  r = u.update(2'000'000);  // duplicate: step 0 is not a sample step
  r = u.update(4'000'000);  // more than 1 h ahead: reset before any nonzero step, advances by 1
  EXPECT_TRUE(r.reset);
  EXPECT_EQ(r.step, 1);
  EXPECT_EQ(r.ticks, 2'000'001);
  r = u.update(4'000'005);
  EXPECT_EQ(r.step, 5);
  r = u.update(4'000'005);
  r = u.update(10);  // sensor reset: advances by the last nonzero step
  EXPECT_TRUE(r.reset);
  EXPECT_EQ(r.step, 5);
  EXPECT_EQ(r.ticks, 2'000'011);
  EXPECT_EQ(u.resets(), 2u);
  r = u.update(15);
  EXPECT_FALSE(r.reset);
  EXPECT_EQ(r.ticks, 2'000'016);
  // The default still advances a reset by one tick.
  lp::TickUnwrapper d;
  d.update(100'000);
  d.update(100'005);
  EXPECT_EQ(d.update(0).step, 1);
}
