// The simulated IG1's LPBUS state machine: every command round trip decoded with the lpbus Parser, modes, NACKs,
// data frames in every format, timestamps and their wrap.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"
#include "imurt/sim/device.hpp"

using namespace imurt;
using namespace imurt::sim;
using lpbus::Command;

namespace {

struct Reply {
  std::uint16_t id = 0, command = 0;
  std::vector<std::uint8_t> payload;
};

std::vector<Reply> parse_all(const std::vector<std::uint8_t>& bytes) {
  lpbus::Parser p;
  std::vector<Reply> out;
  p.feed(bytes, 0, [&](const lpbus::Frame& f) {
    out.push_back({f.sensor_id, f.command, std::vector<std::uint8_t>(f.payload.begin(), f.payload.end())});
  });
  EXPECT_EQ(p.stats().bytes_skipped, 0u);
  return out;
}

class DeviceTest : public ::testing::Test {
 protected:
  void SetUp() override { make(default_config()); }
  void make(const SimConfig& c) {
    cfg = c;
    dev = std::make_unique<Device>(cfg);
    gen = std::make_unique<Generator>(cfg, true);
  }
  std::vector<Reply> send_bytes(const std::vector<std::uint8_t>& req) {
    std::vector<std::uint8_t> out;
    dev->receive(req, out);
    return parse_all(out);
  }
  Reply send(Command c, std::optional<std::uint32_t> v = std::nullopt, std::uint16_t id = 1) {
    std::array<std::uint8_t, 64> buf{};
    const std::size_t n = v ? lpbus::encode_command_u32(id, c, *v, buf) : lpbus::encode_command(id, c, buf);
    auto r = send_bytes(std::vector<std::uint8_t>(buf.begin(), buf.begin() + static_cast<long>(n)));
    EXPECT_EQ(r.size(), 1u) << lpbus::command_name(static_cast<std::uint16_t>(c));
    return r.empty() ? Reply{} : r[0];
  }
  bool acked(Command c, std::uint32_t v) {
    const Reply r = send(c, v);
    EXPECT_TRUE(r.command == 0 || r.command == 1);
    EXPECT_TRUE(r.payload.empty());
    return r.command == static_cast<std::uint16_t>(Command::kAck);
  }
  std::uint32_t get_u32(Command c) {
    const Reply r = send(c);
    EXPECT_EQ(r.command, static_cast<std::uint16_t>(c));
    return lpbus::decode_u32(r.payload).value_or(0xDEADBEEF);
  }
  std::string get_str(Command c) {
    const Reply r = send(c);
    EXPECT_EQ(r.command, static_cast<std::uint16_t>(c));
    EXPECT_EQ(r.payload.size(), 24u);
    return std::string(lpbus::decode_string24(r.payload));
  }
  // Steps one sample; returns the data frame bytes (empty in command mode).
  std::vector<std::uint8_t> step(WireTruth* wt = nullptr) {
    TrueSample t;
    RawSample r;
    EXPECT_TRUE(gen->next(t, r));
    std::array<std::uint8_t, lpbus::kMaxEncodedFrame> buf{};
    const std::size_t n = dev->on_sample(t, r, buf, wt);
    last_truth = t;
    last_raw = r;
    return std::vector<std::uint8_t>(buf.begin(), buf.begin() + static_cast<long>(n));
  }
  SimConfig cfg;
  std::unique_ptr<Device> dev;
  std::unique_ptr<Generator> gen;
  TrueSample last_truth;
  RawSample last_raw;
};

}  // namespace

TEST_F(DeviceTest, StreamsOnPowerUpAndSwitchesModes) {
  EXPECT_TRUE(dev->streaming());
  auto f = parse_all(step());
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].command, 9);
  EXPECT_EQ(f[0].id, 1);
  EXPECT_EQ(send(Command::kGotoCommandMode).command, 0);
  EXPECT_FALSE(dev->streaming());
  EXPECT_TRUE(step().empty());
  EXPECT_EQ(get_u32(Command::kGetSensorStatus) & 1u, 1u);
  EXPECT_EQ(send(Command::kGotoStreamMode).command, 0);
  EXPECT_EQ(parse_all(step()).size(), 1u);
}

TEST_F(DeviceTest, StartsInCommandModeWhenConfigured) {
  SimConfig c = default_config();
  c.device.start_in_command_mode = true;
  make(c);
  EXPECT_FALSE(dev->streaming());
  EXPECT_TRUE(step().empty());
}

TEST_F(DeviceTest, StrictModeNacksSetsWhileStreaming) {
  EXPECT_EQ(send(Command::kSetStreamFreq, 50).command, 1);
  EXPECT_EQ(send(Command::kGetSensorModel).command, 1);
  EXPECT_EQ(dev->stream_hz(), 100);
}

TEST_F(DeviceTest, EveryGetAndSetRoundTrips) {
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  EXPECT_EQ(get_str(Command::kGetSensorModel), cfg.device.model);
  EXPECT_EQ(get_str(Command::kGetFirmwareInfo), cfg.device.firmware);
  EXPECT_EQ(get_str(Command::kGetSerialNumber), cfg.device.serial);
  EXPECT_EQ(get_str(Command::kGetFilterVersion), cfg.device.filter_version);
  struct Reg {
    Command set, get;
    std::uint32_t power_up, good, bad;
  } regs[] = {
      {Command::kSetImuTransmitData, Command::kGetImuTransmitData, 0x1080D, 0x1FFFF, 0x20000},
      {Command::kSetStreamFreq, Command::kGetStreamFreq, 100, 250, 400},
      {Command::kSetDegradOutput, Command::kGetDegradOutput, 0, 1, 2},
      {Command::kSetAccRange, Command::kGetAccRange, 16, 4, 3},
      {Command::kSetGyrRange, Command::kGetGyrRange, 2000, 400, 500},
      {Command::kSetEnableGyrAutocalibration, Command::kGetEnableGyrAutocalibration, 0, 1, 7},
      {Command::kSetMagRange, Command::kGetMagRange, 8, 16, 5},
      {Command::kSetFilterMode, Command::kGetFilterMode, 2, 4, 5},
      {Command::kSetCanStartId, Command::kGetCanStartId, 0x514, 0x100, 0x800},
      {Command::kSetCanBaudrate, Command::kGetCanBaudrate, 500, 1000, 999},
      {Command::kSetCanDataPrecision, Command::kGetCanDataPrecision, 0, 1, 2},
      {Command::kSetCanMode, Command::kGetCanMode, 1, 0, 2},
      {Command::kSetCanHeartbeat, Command::kGetCanHeartbeat, 1, 10, 3},
      {Command::kSetUartBaudrate, Command::kGetUartBaudrate, 921600, 115200, 12345},
      {Command::kSetUartFormat, Command::kGetUartFormat, 0, 0, 1},  // ASCII output is not simulated
      {Command::kSetLpbusDataPrecision, Command::kGetLpbusDataPrecision, 1, 0, 2},
  };
  for (const Reg& r : regs) {
    const char* name = lpbus::command_name(static_cast<std::uint16_t>(r.set));
    EXPECT_EQ(get_u32(r.get), r.power_up) << name;
    EXPECT_FALSE(acked(r.set, r.bad)) << name;
    EXPECT_EQ(get_u32(r.get), r.power_up) << name << " changed by a NACKed SET";
    EXPECT_TRUE(acked(r.set, r.good)) << name;
    EXPECT_EQ(get_u32(r.get), r.good) << name;
  }
  EXPECT_EQ(dev->stream_hz(), 250);
  // SET without its u32 payload: NACK.
  EXPECT_EQ(send(Command::kSetAccRange).command, 1);
  // Actions.
  EXPECT_TRUE(acked(Command::kSetOrientationOffset, 1));
  EXPECT_FALSE(acked(Command::kSetOrientationOffset, 3));
  EXPECT_EQ(send(Command::kResetOrientationOffset).command, 0);
  EXPECT_EQ(send(Command::kStartGyrCalibration).command, 0);
  EXPECT_EQ(get_u32(Command::kGetSensorStatus) & 2u, 2u);
  // Unsupported: NACK.
  EXPECT_EQ(send(Command::kStartSync).command, 1);
  EXPECT_EQ(send(Command::kStopSync).command, 1);
  EXPECT_EQ(send(static_cast<Command>(777)).command, 1);
}

TEST_F(DeviceTest, CanMappingRoundTrip) {
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  std::array<std::uint32_t, 16> m{};
  for (std::uint32_t i = 0; i < 16; ++i) m[i] = i + 1;
  std::array<std::uint8_t, 128> buf{};
  std::size_t n = lpbus::encode_command_can_mapping(1, m, buf);
  auto r = send_bytes({buf.begin(), buf.begin() + static_cast<long>(n)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].command, 0);
  const Reply g = send(Command::kGetCanMapping);
  EXPECT_EQ(lpbus::decode_can_mapping(g.payload), m);
  m[3] = 46;  // no such channel code
  n = lpbus::encode_command_can_mapping(1, m, buf);
  r = send_bytes({buf.begin(), buf.begin() + static_cast<long>(n)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].command, 1);
}

TEST_F(DeviceTest, SensorIdAddressingAndChange) {
  ASSERT_EQ(send(Command::kGotoCommandMode, std::nullopt, 0).command, 0);  // broadcast id 0 accepted
  std::array<std::uint8_t, 16> buf{};
  const std::size_t n = lpbus::encode_command(7, Command::kGetImuId, buf);
  EXPECT_TRUE(send_bytes({buf.begin(), buf.begin() + static_cast<long>(n)}).empty());  // other sensor's id
  EXPECT_EQ(dev->counters().other_id, 1u);
  const Reply ack = send(Command::kSetImuId, 5);
  EXPECT_EQ(ack.command, 0);
  EXPECT_EQ(ack.id, 1);  // answered under the old id
  const Reply r = send(Command::kGetImuId, std::nullopt, 5);
  EXPECT_EQ(r.id, 5);
  EXPECT_EQ(lpbus::decode_u32(r.payload), 5u);
  EXPECT_EQ(send(Command::kSetImuId, 0x10000, 5).command, 1);
}

TEST_F(DeviceTest, WriteRegistersSurvivesPowerCycleRestoreFactoryDoesNot) {
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  ASSERT_TRUE(acked(Command::kSetStreamFreq, 500));
  ASSERT_TRUE(acked(Command::kSetLpbusDataPrecision, 0));
  ASSERT_EQ(send(Command::kWriteRegisters).command, 0);
  ASSERT_TRUE(acked(Command::kSetAccRange, 2));  // not saved
  dev->power_cycle(1.0);
  EXPECT_TRUE(dev->streaming());
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  EXPECT_EQ(get_u32(Command::kGetStreamFreq), 500u);
  EXPECT_EQ(get_u32(Command::kGetLpbusDataPrecision), 0u);
  EXPECT_EQ(get_u32(Command::kGetAccRange), 16u);
  ASSERT_EQ(send(Command::kRestoreFactoryValue).command, 0);
  EXPECT_EQ(get_u32(Command::kGetStreamFreq), 100u);
  EXPECT_EQ(get_u32(Command::kGetLpbusDataPrecision), 1u);
}

TEST_F(DeviceTest, LegacyChecksumFirmware) {
  SimConfig c = default_config();
  c.device.legacy_host_checksum = true;
  make(c);
  std::array<std::uint8_t, 16> buf{};
  std::size_t n = lpbus::encode_command(1, Command::kGotoCommandMode, buf, lpbus::HostChecksum::kLegacy);
  auto r = send_bytes({buf.begin(), buf.begin() + static_cast<long>(n)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].command, 0);
  n = lpbus::encode_command(1, Command::kGetImuId, buf);  // standard LRC: not understood (payload-less: differs)
  EXPECT_TRUE(send_bytes({buf.begin(), buf.begin() + static_cast<long>(n)}).empty());
}

TEST_F(DeviceTest, DataFramesDecodeInEveryFormatWithRightTimestamps) {
  for (bool p32 : {true, false}) {
    for (bool rad : {false, true}) {
      SimConfig c = default_config();
      c.device.transmit_mask = lpbus::kValidMask;  // every output
      c.device.precision32 = p32;
      c.device.radians = rad;
      c.rate_hz = 250;
      c.profile.type = ProfileType::kMultiPose;
      c.profile.initial_static_s = 0.2;
      make(c);
      const lpbus::DataFormat fmt = dev->format();
      for (int k = 0; k < 1000; ++k) {
        WireTruth wt;
        auto frames = parse_all(step(&wt));
        ASSERT_EQ(frames.size(), 1u);
        ASSERT_EQ(frames[0].payload.size(), lpbus::data_payload_size(fmt));
        lpbus::ImuData d;
        ASSERT_TRUE(lpbus::decode_data(frames[0].payload, fmt, d));
        EXPECT_EQ(d.timestamp_ticks, static_cast<std::uint32_t>(2 * k)) << "250 Hz = 2 ticks per sample";
        EXPECT_EQ(wt.ticks, d.timestamp_ticks);
        ImuSample s;
        lpbus::to_sample(d, fmt, lpbus::GyroSource::kAuto, s);
        EXPECT_EQ(s.acc, wt.sample.acc);
        EXPECT_EQ(s.gyr, wt.sample.gyr);
        // Values against the simulated measurement, to the wire's resolution.
        const double acc_tol = p32 ? 1e-5 : 0.0006 * kStandardGravity;
        const double gyr_tol = p32 ? 1e-5 : (rad ? 0.006 : 0.06 * kDegToRad);
        for (int i = 0; i < 3; ++i) {
          EXPECT_NEAR(s.acc[i], last_raw.acc(i), acc_tol);
          EXPECT_NEAR(s.gyr[i], last_raw.gyr(i), gyr_tol);
        }
        const auto& q = d.value[lpbus::kQuaternion];
        const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        EXPECT_NEAR(qn, 1.0, p32 ? 1e-6 : 3e-4);
        EXPECT_NEAR(d.value[lpbus::kTemperature][0], 25.0, 0.01);
        EXPECT_NEAR(d.value[lpbus::kPressure][0], 100.0, 0.01);
        const auto& m = d.value[lpbus::kMagRaw];
        EXPECT_NEAR(std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]), 48.58, 0.05);
        const auto& la = d.value[lpbus::kLinearAcc];
        if (last_truth.motion.is_static) {
          EXPECT_LT(std::abs(la[2]), 0.08);  // g units: only noise (std 0.015 g at 250 Hz) when still
        }
      }
    }
  }
}

TEST_F(DeviceTest, TimestampWrapsAndSetTimestamp) {
  SimConfig c = default_config();
  c.rate_hz = 500;
  c.device.start_ticks = 0xFFFFFFF0u;
  make(c);
  std::uint32_t prev = 0;
  for (int k = 0; k < 40; ++k) {
    WireTruth wt;
    step(&wt);
    if (k > 0) {
      EXPECT_EQ(static_cast<std::uint32_t>(wt.ticks - prev), 1u);
    }
    prev = wt.ticks;
  }
  EXPECT_EQ(prev, 0xFFFFFFF0u + 39u);  // wrapped past 0
  EXPECT_EQ(send(Command::kSetTimestamp, 1000).command, 0);
  WireTruth wt;
  step(&wt);
  EXPECT_EQ(wt.ticks, 1001u);  // set at the last sample; one sample (2 ms) later
}

TEST_F(DeviceTest, GetImuDataInCommandMode) {
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  step();
  const Reply r = send(Command::kGetImuData);
  EXPECT_EQ(r.command, 9);
  lpbus::ImuData d;
  EXPECT_TRUE(lpbus::decode_data(r.payload, dev->format(), d));
}

TEST_F(DeviceTest, StreamFrequencyChangesFrameRate) {
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  ASSERT_TRUE(acked(Command::kSetStreamFreq, 50));
  ASSERT_EQ(send(Command::kGotoStreamMode).command, 0);
  gen->set_rate(dev->stream_hz());  // what the runner does after each reply
  WireTruth a, b;
  step(&a);
  step(&b);
  EXPECT_EQ(b.ticks - a.ticks, 10u);  // 20 ms
}

TEST_F(DeviceTest, GyroCalibrationEstimatesBias) {
  SimConfig c = default_config();
  c.device.transmit_mask = (1u << lpbus::kGyrIRaw) | (1u << lpbus::kGyrIBiasCalibrated);
  c.device.radians = true;
  c.device.gyr_calibration_s = 0.5;
  make(c);
  ASSERT_EQ(send(Command::kGotoCommandMode).command, 0);
  ASSERT_EQ(send(Command::kStartGyrCalibration).command, 0);
  for (int k = 0; k < 60; ++k) step();
  EXPECT_EQ(get_u32(Command::kGetSensorStatus) & 2u, 0u);  // finished
  ASSERT_EQ(send(Command::kGotoStreamMode).command, 0);
  double mean[3] = {0, 0, 0};
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    auto f = parse_all(step());
    lpbus::ImuData d;
    ASSERT_TRUE(lpbus::decode_data(f.at(0).payload, dev->format(), d));
    for (int i = 0; i < 3; ++i) mean[i] += d.value[lpbus::kGyrIBiasCalibrated][static_cast<std::size_t>(i)] / n;
  }
  for (double m : mean) EXPECT_LT(std::abs(m), 2e-3);  // bias ~3e-3 rad/s removed to the noise level
}
