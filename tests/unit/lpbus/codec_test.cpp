// Frame and command codec: the protocol doc's worked examples, checksums, every command encoder round trip.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes frame_bytes(std::span<const std::uint8_t> buf, std::size_t n) {
  return Bytes(buf.begin(), buf.begin() + n);
}

struct Got {
  std::uint16_t id;
  std::uint16_t cmd;
  Bytes payload;
};

std::vector<Got> parse_all(const Bytes& b, lp::HostChecksum cs = lp::HostChecksum::kStandard) {
  lp::Parser parser(lp::kMaxPayload, cs);
  std::vector<Got> out;
  parser.feed(b, 0, [&](const lp::Frame& f) {
    out.push_back({f.sensor_id, f.command, Bytes(f.payload.begin(), f.payload.end())});
  });
  return out;
}

// Checks a parsed payload of the given kind against the values EveryCommandRoundTrip encodes.
void expect_payload(lp::PayloadKind kind, const Bytes& payload, std::uint32_t value,
                    const std::array<std::uint32_t, 16>& mapping) {
  switch (kind) {
    case lp::PayloadKind::kNone:
    case lp::PayloadKind::kAckNack:
      EXPECT_TRUE(payload.empty());
      break;
    case lp::PayloadKind::kU32:
      EXPECT_EQ(lp::decode_u32(payload), value);
      break;
    case lp::PayloadKind::kString24:
      EXPECT_EQ(lp::decode_string24(payload), "LPMS-IG1-RS232");
      break;
    case lp::PayloadKind::kCanMapping:
      EXPECT_EQ(lp::decode_can_mapping(payload), mapping);
      break;
    case lp::PayloadKind::kImuData: {
      lp::ImuData d{};
      ASSERT_TRUE(lp::decode_data(payload, {.mask = 0x11BAB, .precision32 = true}, d));
      EXPECT_EQ(d.timestamp_ticks, 77u);
      break;
    }
    default:
      break;
  }
}

}  // namespace

TEST(LpbusCodec, WorkedExampleGotoCommandMode) {
  std::array<std::uint8_t, 32> buf{};
  const std::size_t n = lp::encode_command(1, lp::Command::kGotoCommandMode, buf);
  EXPECT_EQ(frame_bytes(buf, n), (Bytes{0x3A, 0x01, 0x00, 0x06, 0x00, 0x00, 0x00, 0x07, 0x00, 0x0D, 0x0A}));
}

TEST(LpbusCodec, WorkedExampleGetSensorStatus) {
  std::array<std::uint8_t, 32> buf{};
  const std::size_t n = lp::encode_command(0, lp::Command::kGetSensorStatus, buf);
  EXPECT_EQ(frame_bytes(buf, n), (Bytes{0x3A, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x08, 0x00, 0x0D, 0x0A}));
}

TEST(LpbusCodec, WorkedExampleSetStreamFreq100) {
  std::array<std::uint8_t, 32> buf{};
  const std::size_t n = lp::encode_command_u32(1, lp::Command::kSetStreamFreq, 100, buf);
  EXPECT_EQ(frame_bytes(buf, n),
            (Bytes{0x3A, 0x01, 0x00, 0x22, 0x00, 0x04, 0x00, 0x64, 0x00, 0x00, 0x00, 0x8B, 0x00, 0x0D, 0x0A}));
}

TEST(LpbusCodec, LrcExample) {
  // id 10, command 11, length 4, payload 01 02 03 04: 10 + 11 + 4 + 10 = 35.
  const Bytes id_to_payload{0x0A, 0x00, 0x0B, 0x00, 0x04, 0x00, 0x01, 0x02, 0x03, 0x04};
  EXPECT_EQ(lp::lrc(id_to_payload), 35);
  std::array<std::uint8_t, 32> buf{};
  const Bytes payload{1, 2, 3, 4};
  const std::size_t n = lp::encode(10, 11, payload, buf);
  ASSERT_EQ(n, 15u);
  EXPECT_EQ(buf[11], 0x23);
  EXPECT_EQ(buf[12], 0x00);
}

TEST(LpbusCodec, LrcWrapsModulo65536) {
  const Bytes ff(300, 0xFF);  // 300 * 255 = 76500 -> 76500 - 65536 = 10964
  EXPECT_EQ(lp::lrc(ff), 10964);
}

// The word-wise LRC sum against a plain byte loop: every length 0..600 at every alignment 0..15.
TEST(LpbusCodec, LrcSumMatchesByteLoop) {
  Bytes data(700);
  unsigned x = 12345;
  for (auto& b : data) {
    x = x * 1103515245u + 12345u;
    b = static_cast<std::uint8_t>(x >> 23);
  }
  data[100] = 0xFF;
  for (std::size_t align = 0; align < 16; ++align) {
    for (std::size_t n = 0; n <= 600; ++n) {
      unsigned naive = 0;
      for (std::size_t i = 0; i < n; ++i) naive += data[align + i];
      ASSERT_EQ(lp::lrc(std::span<const std::uint8_t>(data.data() + align, n)), naive & 0xFFFFu)
          << "n " << n << " align " << align;
    }
  }
}

TEST(LpbusCodec, LegacyHostChecksum) {
  // SET_STREAM_FREQ 100 to id 1: cmd 34 + len 4 + 100 = 138 (0x8A); the standard LRC is 139 (id 1 counted).
  std::array<std::uint8_t, 32> buf{};
  const std::size_t n = lp::encode_command_u32(1, lp::Command::kSetStreamFreq, 100, buf, lp::HostChecksum::kLegacy);
  ASSERT_EQ(n, 15u);
  EXPECT_EQ(buf[11], 0x8A);
  EXPECT_EQ(buf[12], 0x00);
  // Words, not bytes: a command id > 255 and a sensor id that the legacy sum leaves out.
  const Bytes payload{0xFF, 0xFF};
  EXPECT_EQ(lp::legacy_checksum(0x0102, payload), 0x0102 + 2 + 0x1FE);
  const std::size_t m = lp::encode(0x0700, 0x0102, payload, buf, lp::HostChecksum::kLegacy);
  ASSERT_EQ(m, 13u);
  EXPECT_EQ(buf[9] | (buf[10] << 8), 0x0102 + 2 + 0x1FE);
  // A legacy-checking parser accepts it, a standard one does not.
  const Bytes frame = frame_bytes(buf, m);
  EXPECT_EQ(parse_all(frame, lp::HostChecksum::kLegacy).size(), 1u);
  EXPECT_TRUE(parse_all(frame).empty());
}

TEST(LpbusCodec, EncodeRejectsSmallBufferAndOversizePayload) {
  std::array<std::uint8_t, 14> small{};
  EXPECT_EQ(lp::encode_command_u32(1, lp::Command::kSetStreamFreq, 100, small), 0u);
  std::array<std::uint8_t, 15> exact{};
  EXPECT_EQ(lp::encode_command_u32(1, lp::Command::kSetStreamFreq, 100, exact), 15u);
  const Bytes big(lp::kMaxPayload + 1, 0);
  std::vector<std::uint8_t> out(1024);
  EXPECT_EQ(lp::encode(1, 9, big, out), 0u);
  const Bytes max(lp::kMaxPayload, 0x3A);
  EXPECT_EQ(lp::encode(1, 9, max, out), lp::kMaxFrameSize);
}

TEST(LpbusCodec, CommandNames) {
  EXPECT_STREQ(lp::command_name(34), "SET_STREAM_FREQ");
  EXPECT_STREQ(lp::command_name(0), "ACK");
  EXPECT_STREQ(lp::command_name(1), "NACK");
  EXPECT_STREQ(lp::command_name(9), "GET_IMU_DATA");
  EXPECT_STREQ(lp::command_name(152), "SET_TIMESTAMP");
  EXPECT_EQ(lp::command_name(2), nullptr);
  EXPECT_EQ(lp::command_name(153), nullptr);
  EXPECT_EQ(lp::command_name(0xFFFF), nullptr);
}

TEST(LpbusCodec, CommandTableCoversEveryEnumValueOnceAscending) {
  const auto table = lp::command_table();
  EXPECT_EQ(table.size(), 54u);  // rows of the protocol doc's table, ACK and NACK counted apart
  for (std::size_t i = 1; i < table.size(); ++i) {
    EXPECT_LT(static_cast<int>(table[i - 1].command), static_cast<int>(table[i].command));
  }
  for (const auto& row : table) {
    const std::string name = row.name;
    const bool is_set = name.rfind("SET_", 0) == 0;
    const bool is_get = name.rfind("GET_", 0) == 0;
    if (is_get) {
      EXPECT_EQ(row.request, lp::PayloadKind::kNone) << name;
      EXPECT_NE(row.reply, lp::PayloadKind::kAckNack) << name;
    }
    if (is_set) {
      EXPECT_EQ(row.reply, lp::PayloadKind::kAckNack) << name;
      EXPECT_NE(row.request, lp::PayloadKind::kNone) << name;
    }
  }
}

// Every command of the table: encode the host request and the device's reply, parse both back.
TEST(LpbusCodec, EveryCommandRoundTrip) {
  const std::array<std::uint32_t, 16> mapping{1, 2, 3, 0, 7, 8, 9, 0, 34, 35, 36, 37, 45, 44, 0, 0xDEADBEEF};
  for (const auto& row : lp::command_table()) {
    if (row.command == lp::Command::kAck || row.command == lp::Command::kNack) continue;
    const auto cmd = static_cast<std::uint16_t>(row.command);
    SCOPED_TRACE(row.name);
    std::array<std::uint8_t, lp::kMaxEncodedFrame> buf{};
    const std::uint32_t value = 0x01020300u + cmd;
    std::size_t n = 0;
    switch (row.request) {
      case lp::PayloadKind::kNone:
        n = lp::encode_command(1, row.command, buf);
        break;
      case lp::PayloadKind::kU32:
        n = lp::encode_command_u32(1, row.command, value, buf);
        break;
      case lp::PayloadKind::kCanMapping:
        n = lp::encode_command_can_mapping(1, mapping, buf);
        break;
      default:
        FAIL() << "unexpected request kind";
    }
    ASSERT_GT(n, 0u);
    auto got = parse_all(frame_bytes(buf, n));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].id, 1);
    EXPECT_EQ(got[0].cmd, cmd);
    expect_payload(row.request, got[0].payload, value, mapping);

    // Reply.
    std::uint16_t expect_cmd = cmd;
    switch (row.reply) {
      case lp::PayloadKind::kAckNack:
        n = lp::encode_ack(1, buf);
        expect_cmd = 0;
        break;
      case lp::PayloadKind::kU32:
        n = lp::encode_reply_u32(1, row.command, value, buf);
        break;
      case lp::PayloadKind::kString24:
        n = lp::encode_reply_string24(1, row.command, "LPMS-IG1-RS232", buf);
        break;
      case lp::PayloadKind::kCanMapping:
        n = lp::encode_reply_can_mapping(1, mapping, buf);
        break;
      case lp::PayloadKind::kImuData: {
        lp::DataFormat fmt{.mask = 0x11BAB, .precision32 = true};
        lp::ImuData d{};
        d.timestamp_ticks = 77;
        n = lp::encode_data_frame(1, d, fmt, buf);
        break;
      }
      default:
        FAIL() << "unexpected reply kind";
    }
    ASSERT_GT(n, 0u);
    got = parse_all(frame_bytes(buf, n));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].cmd, expect_cmd);
    expect_payload(row.reply, got[0].payload, value, mapping);
  }
}

TEST(LpbusCodec, AckNackBytes) {
  std::array<std::uint8_t, 16> buf{};
  std::size_t n = lp::encode_ack(1, buf);
  EXPECT_EQ(frame_bytes(buf, n), (Bytes{0x3A, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x0D, 0x0A}));
  n = lp::encode_nack(1, buf);
  EXPECT_EQ(frame_bytes(buf, n), (Bytes{0x3A, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x02, 0x00, 0x0D, 0x0A}));
}

TEST(LpbusCodec, String24PaddingAndTruncation) {
  std::array<std::uint8_t, 64> buf{};
  std::size_t n = lp::encode_reply_string24(1, lp::Command::kGetFirmwareInfo, "3.2.1", buf);
  ASSERT_EQ(n, lp::frame_size(24));
  for (std::size_t i = 7 + 5; i < 7 + 24; ++i) EXPECT_EQ(buf[i], 0) << i;
  auto payload = std::span<const std::uint8_t>(buf.data() + 7, 24);
  EXPECT_EQ(lp::decode_string24(payload), "3.2.1");
  // 30 characters: truncated to 24, no terminator on the wire, decoded as all 24.
  const std::string longer = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123";
  n = lp::encode_reply_string24(1, lp::Command::kGetSerialNumber, longer, buf);
  ASSERT_EQ(n, lp::frame_size(24));
  EXPECT_EQ(lp::decode_string24(payload), longer.substr(0, 24));
  // Empty string: all padding.
  n = lp::encode_reply_string24(1, lp::Command::kGetSensorModel, "", buf);
  EXPECT_EQ(lp::decode_string24(payload), "");
  n = lp::encode_reply_string24(1, lp::Command::kGetSensorModel, std::string_view{}, buf);  // null data
  EXPECT_EQ(n, lp::frame_size(24));
  EXPECT_EQ(lp::decode_string24(payload), "");
  // Wrong sizes.
  EXPECT_EQ(lp::decode_string24(std::span<const std::uint8_t>(buf.data() + 7, 23)), "");
}

TEST(LpbusCodec, PayloadDecodersCheckSize) {
  const Bytes four{0x78, 0x56, 0x34, 0x12};
  EXPECT_EQ(lp::decode_u32(four), 0x12345678u);
  EXPECT_FALSE(lp::decode_u32(Bytes{1, 2, 3}).has_value());
  EXPECT_FALSE(lp::decode_u32(Bytes{1, 2, 3, 4, 5}).has_value());
  EXPECT_FALSE(lp::decode_can_mapping(Bytes(63, 0)).has_value());
  EXPECT_FALSE(lp::decode_can_mapping(Bytes(65, 0)).has_value());
  Bytes m(64, 0);
  m[60] = 45;
  m[0] = 1;
  const auto mapping = lp::decode_can_mapping(m);
  ASSERT_TRUE(mapping.has_value());
  EXPECT_EQ((*mapping)[0], 1u);
  EXPECT_EQ((*mapping)[15], 45u);
}
