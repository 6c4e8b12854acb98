// Incremental parser: framing, resync, counters, any chunking gives the same frames.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;
using Bytes = std::vector<std::uint8_t>;

namespace {

struct Got {
  std::uint16_t id;
  std::uint16_t cmd;
  Bytes payload;
  imurt::Nanoseconds host;
  bool operator==(const Got& o) const { return id == o.id && cmd == o.cmd && payload == o.payload; }
};

Bytes make_frame(std::uint16_t id, std::uint16_t cmd, const Bytes& payload) {
  Bytes out(lp::frame_size(payload.size()));
  EXPECT_EQ(lp::encode(id, cmd, payload, out), out.size());
  return out;
}

void append(Bytes& a, const Bytes& b) { a.insert(a.end(), b.begin(), b.end()); }

void expect_accounting(const lp::Parser& p) {
  const auto& s = p.stats();
  EXPECT_EQ(s.bytes_total, s.bytes_in_frames + s.bytes_skipped + p.pending());
}

std::vector<Got> feed_whole(lp::Parser& p, const Bytes& b, imurt::Nanoseconds t = 0) {
  std::vector<Got> out;
  p.feed(b, t, [&](const lp::Frame& f) {
    out.push_back({f.sensor_id, f.command, Bytes(f.payload.begin(), f.payload.end()), f.host_time_ns});
  });
  return out;
}

}  // namespace

TEST(LpbusParser, PayloadWithDelimiterBytes) {
  // CR, LF and ':' inside the payload must not split the frame.
  const Bytes payload{0x0D, 0x0A, 0x3A, 0x3A, 0x0D, 0x0A, 0x00, 0x3A};
  Bytes stream = make_frame(1, 9, payload);
  append(stream, make_frame(1, 0, {}));
  lp::Parser p;
  const auto got = feed_whole(p, stream, 42);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].payload, payload);
  EXPECT_EQ(got[0].host, 42);
  EXPECT_EQ(got[1].cmd, 0);
  EXPECT_EQ(p.stats().frames_ok, 2u);
  EXPECT_EQ(p.stats().bytes_skipped, 0u);
  expect_accounting(p);
}

TEST(LpbusParser, LeadingGarbageIsSkipped) {
  Bytes stream{0x00, 0x11, 0x0D, 0x0A, 0xFF};
  append(stream, make_frame(1, 8, {1, 2, 3, 4}));
  lp::Parser p;
  const auto got = feed_whole(p, stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(p.stats().bytes_skipped, 5u);
  expect_accounting(p);
}

TEST(LpbusParser, ByteByByteSameAsWhole) {
  Bytes stream;
  for (int i = 0; i < 20; ++i) append(stream, make_frame(1, 9, Bytes(static_cast<std::size_t>(i), 0x3A)));
  lp::Parser whole;
  const auto a = feed_whole(whole, stream);
  lp::Parser bytewise;
  std::vector<Got> b;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    bytewise.feed(std::span<const std::uint8_t>(stream.data() + i, 1), static_cast<imurt::Nanoseconds>(i),
                  [&](const lp::Frame& f) {
                    b.push_back({f.sensor_id, f.command, Bytes(f.payload.begin(), f.payload.end()), f.host_time_ns});
                  });
  }
  EXPECT_EQ(a, b);
  ASSERT_EQ(b.size(), 20u);
  // The host time is the one of the chunk that completed each frame: its last byte.
  std::size_t end = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    end += lp::frame_size(i);
    EXPECT_EQ(b[i].host, static_cast<imurt::Nanoseconds>(end - 1));
  }
  expect_accounting(bytewise);
}
