// Incremental parser: framing, resync, counters, any chunking gives the same frames.
#include <gtest/gtest.h>

#include <algorithm>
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

void append(Bytes& a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
}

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

namespace {

// Reference model of the framing rule, written independently of the parser: a whole-buffer scan.
struct RefResult {
  std::vector<Got> frames;
  std::vector<std::size_t> offsets;
  std::uint64_t bad_checksum = 0, bad_terminator = 0, oversize = 0, skipped = 0;
  std::size_t pending = 0;
};

RefResult reference_parse(const Bytes& s, std::size_t max_payload = lp::kMaxPayload) {
  RefResult r;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] != 0x3A) {
      ++r.skipped;
      ++i;
      continue;
    }
    if (s.size() - i < 7) break;  // incomplete header: pending
    const std::size_t len = s[i + 5] | (s[i + 6] << 8);
    if (len > max_payload) {
      ++r.oversize;
      ++r.skipped;
      ++i;
      continue;
    }
    if (s.size() - i < 11 + len) break;  // incomplete frame: pending
    if (s[i + 9 + len] != 0x0D || s[i + 10 + len] != 0x0A) {
      ++r.bad_terminator;
      ++r.skipped;
      ++i;
      continue;
    }
    unsigned sum = 0;
    for (std::size_t k = i + 1; k < i + 7 + len; ++k) sum += s[k];
    if ((sum & 0xFFFF) != static_cast<unsigned>(s[i + 7 + len] | (s[i + 8 + len] << 8))) {
      ++r.bad_checksum;
      ++r.skipped;
      ++i;
      continue;
    }
    r.frames.push_back(
        {static_cast<std::uint16_t>(s[i + 1] | (s[i + 2] << 8)), static_cast<std::uint16_t>(s[i + 3] | (s[i + 4] << 8)),
         Bytes(s.begin() + static_cast<std::ptrdiff_t>(i + 7), s.begin() + static_cast<std::ptrdiff_t>(i + 7 + len)),
         0});
    r.offsets.push_back(i);
    i += 11 + len;
  }
  r.pending = s.size() - i;
  return r;
}

// A stream of data frames and command replies, with corruption of every kind at random places.
Bytes corrupted_stream(std::mt19937& rng, int frames, double corrupt_prob) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<double> u(0, 1);
  Bytes s;
  for (int i = 0; i < frames; ++i) {
    Bytes payload(static_cast<std::size_t>(std::uniform_int_distribution<int>(0, 120)(rng)));
    for (auto& b : payload) {
      // Plenty of delimiter bytes inside payloads.
      const int k = byte(rng);
      b = k < 40 ? 0x3A : (k < 60 ? 0x0D : (k < 80 ? 0x0A : static_cast<std::uint8_t>(k)));
    }
    Bytes f =
        make_frame(static_cast<std::uint16_t>(byte(rng) & 3), static_cast<std::uint16_t>(byte(rng) % 160), payload);
    if (u(rng) < corrupt_prob) {
      switch (std::uniform_int_distribution<int>(0, 5)(rng)) {
        case 0:  // flip a bit anywhere
          f[std::uniform_int_distribution<std::size_t>(0, f.size() - 1)(rng)] ^=
              static_cast<std::uint8_t>(1u << std::uniform_int_distribution<int>(0, 7)(rng));
          break;
        case 1:  // drop 1-3 bytes (flow control ate them)
          for (int k = std::uniform_int_distribution<int>(1, 3)(rng); k > 0 && f.size() > 1; --k)
            f.erase(f.begin() +
                    std::uniform_int_distribution<std::ptrdiff_t>(1, static_cast<std::ptrdiff_t>(f.size()) - 1)(rng));
          break;
        case 2:  // corrupt the length field high byte: oversize
          f[6] = static_cast<std::uint8_t>(0x01 + byte(rng) % 0xFE);
          break;
        case 3:  // corrupt the length low byte: claims a different end
          f[5] = static_cast<std::uint8_t>(byte(rng));
          break;
        case 4:  // burst of garbage before the frame, with start bytes in it
          for (int k = std::uniform_int_distribution<int>(1, 40)(rng); k > 0; --k)
            s.push_back(byte(rng) < 64 ? 0x3A : static_cast<std::uint8_t>(byte(rng)));
          break;
        case 5:  // truncate the frame
          f.resize(std::uniform_int_distribution<std::size_t>(1, f.size() - 1)(rng));
          break;
      }
    }
    append(s, f);
  }
  return s;
}

struct ChunkedRun {
  std::vector<Got> frames;
  lp::ParserStats stats;
  std::size_t pending = 0;
};

ChunkedRun feed_at_splits(const Bytes& s, std::vector<std::size_t> cuts) {
  std::sort(cuts.begin(), cuts.end());
  lp::Parser p;
  ChunkedRun run;
  std::size_t prev = 0;
  cuts.push_back(s.size());
  for (std::size_t c : cuts) {
    p.feed(std::span<const std::uint8_t>(s.data() + prev, c - prev), 0, [&](const lp::Frame& f) {
      run.frames.push_back({f.sensor_id, f.command, Bytes(f.payload.begin(), f.payload.end()), 0});
    });
    prev = c;
  }
  run.stats = p.stats();
  run.pending = p.pending();
  return run;
}

void expect_matches_reference(const ChunkedRun& run, const RefResult& ref, std::size_t total) {
  ASSERT_EQ(run.frames.size(), ref.frames.size());
  EXPECT_TRUE(run.frames == ref.frames);
  EXPECT_EQ(run.stats.frames_ok, ref.frames.size());
  EXPECT_EQ(run.stats.bad_checksum, ref.bad_checksum);
  EXPECT_EQ(run.stats.bad_terminator, ref.bad_terminator);
  EXPECT_EQ(run.stats.oversize_length, ref.oversize);
  EXPECT_EQ(run.stats.bytes_skipped, ref.skipped);
  EXPECT_EQ(run.pending, ref.pending);
  EXPECT_EQ(run.stats.bytes_total, total);
  EXPECT_EQ(run.stats.bytes_total, run.stats.bytes_in_frames + run.stats.bytes_skipped + run.pending);
}

}  // namespace

TEST(LpbusParser, CorruptLengthDoesNotSwallowFollowingFrames) {
  // A frame whose length claims 200 bytes, followed by five short good frames that fit inside that claim.
  Bytes bad = make_frame(1, 9, Bytes(8, 0x55));
  bad[5] = 200;
  Bytes stream = bad;
  for (int i = 0; i < 5; ++i) append(stream, make_frame(1, 9, Bytes(4, static_cast<std::uint8_t>(i))));
  append(stream, Bytes(220, 0x00));  // enough bytes behind for the bad frame's claimed end to be in the input
  for (bool chunked : {false, true}) {
    lp::Parser p;
    std::vector<Got> got;
    auto cb = [&](const lp::Frame& f) {
      got.push_back({f.sensor_id, f.command, Bytes(f.payload.begin(), f.payload.end()), 0});
    };
    if (chunked) {
      for (std::size_t i = 0; i < stream.size(); i += 3)
        p.feed(std::span<const std::uint8_t>(stream.data() + i, std::min<std::size_t>(3, stream.size() - i)), 0, cb);
    } else {
      p.feed(stream, 0, cb);
    }
    ASSERT_EQ(got.size(), 5u) << "chunked " << chunked;
    for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(got[i].payload, Bytes(4, static_cast<std::uint8_t>(i)));
    EXPECT_EQ(p.stats().bad_terminator + p.stats().bad_checksum, 1u);
    expect_accounting(p);
  }
}

TEST(LpbusParser, OversizeLengthResyncsAtNextStartByte) {
  Bytes stream{0x3A, 0x01, 0x00, 0x09, 0x00, 0x01, 0x01};  // length 257 > 256
  append(stream, make_frame(1, 8, {1, 0, 0, 0}));
  lp::Parser p;
  const auto got = feed_whole(p, stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(p.stats().oversize_length, 1u);
  EXPECT_EQ(p.stats().bytes_skipped, 7u);  // the bad start byte, then 6 bytes hunting for the next 0x3A
  expect_accounting(p);
  // A parser limited to a smaller payload calls a 120-byte frame oversize.
  lp::Parser small(64);
  const auto none = feed_whole(small, make_frame(1, 9, Bytes(120, 1)));
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(small.stats().oversize_length, 1u);
  expect_accounting(small);
}

TEST(LpbusParser, BadChecksumAndBadTerminatorCounted) {
  Bytes bad_lrc = make_frame(1, 9, {1, 2, 3});
  bad_lrc[10] ^= 0x01;  // LRC low byte
  Bytes bad_crlf = make_frame(1, 9, {1, 2, 3});
  bad_crlf[bad_crlf.size() - 1] = 0x0B;
  Bytes stream = bad_lrc;
  append(stream, make_frame(1, 9, {4}));
  append(stream, bad_crlf);
  append(stream, make_frame(1, 9, {5}));
  lp::Parser p;
  const auto got = feed_whole(p, stream);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].payload, Bytes{4});
  EXPECT_EQ(got[1].payload, Bytes{5});
  EXPECT_EQ(p.stats().bad_checksum, 1u);
  EXPECT_EQ(p.stats().bad_terminator, 1u);
  EXPECT_EQ(p.stats().bytes_skipped, bad_lrc.size() + bad_crlf.size());
  expect_accounting(p);
}

TEST(LpbusParser, FrameHiddenInsideBadFrameIsFoundInBufferedPath) {
  // A bad frame whose payload contains a complete good frame: the resync must find it on both paths, including
  // when the bad frame was buffered across chunks.
  const Bytes inner = make_frame(2, 8, {9, 9, 9, 9});
  Bytes payload{0xAA};
  append(payload, inner);
  append(payload, Bytes{0xBB, 0xCC});
  Bytes outer = make_frame(1, 9, payload);
  outer[outer.size() - 3] ^= 0xFF;  // break the outer LRC
  Bytes stream = outer;
  append(stream, make_frame(1, 0, {}));
  const RefResult ref = reference_parse(stream);
  ASSERT_EQ(ref.frames.size(), 2u);
  EXPECT_EQ(ref.frames[0].id, 2);
  for (std::size_t cut = 1; cut < stream.size(); ++cut) {
    SCOPED_TRACE(cut);
    expect_matches_reference(feed_at_splits(stream, {cut}), ref, stream.size());
  }
}

TEST(LpbusParser, ResetDropsPendingAsSkipped) {
  const Bytes f = make_frame(1, 9, Bytes(20, 7));
  lp::Parser p;
  std::size_t n = 0;
  p.feed(std::span<const std::uint8_t>(f.data(), 10), 0, [&](const lp::Frame&) { ++n; });
  EXPECT_EQ(p.pending(), 10u);
  p.reset();
  EXPECT_EQ(p.pending(), 0u);
  EXPECT_EQ(p.stats().bytes_skipped, 10u);
  p.feed(std::span<const std::uint8_t>(f.data() + 10, f.size() - 10), 0, [&](const lp::Frame&) { ++n; });
  p.feed(f, 0, [&](const lp::Frame&) { ++n; });
  EXPECT_EQ(n, 1u);
  expect_accounting(p);
}

TEST(LpbusParser, PendingStartsWithStartByteAndCompletes) {
  const Bytes f = make_frame(1, 9, Bytes(100, 0x3A));
  lp::Parser p;
  int n = 0;
  Bytes lead{0x01, 0x02};
  append(lead, Bytes(f.begin(), f.begin() + 5));
  p.feed(lead, 0, [&](const lp::Frame&) { ++n; });
  EXPECT_EQ(p.pending(), 5u);
  EXPECT_EQ(p.stats().bytes_skipped, 2u);
  p.feed(std::span<const std::uint8_t>(f.data() + 5, f.size() - 5), 7, [&](const lp::Frame& fr) {
    ++n;
    EXPECT_EQ(fr.payload.size(), 100u);
    EXPECT_EQ(fr.host_time_ns, 7);
  });
  EXPECT_EQ(n, 1);
  EXPECT_EQ(p.pending(), 0u);
  expect_accounting(p);
}

TEST(LpbusParser, WholeFeedMatchesReferenceOnCorruptedStreams) {
  std::mt19937 rng(12345);
  for (int round = 0; round < 50; ++round) {
    const Bytes s = corrupted_stream(rng, 200, 0.2);
    expect_matches_reference(feed_at_splits(s, {}), reference_parse(s), s.size());
  }
}

// Property: any chunking gives the same frames and counters as the reference. Thousands of random split sets over a
// stream with every kind of corruption, plus every single split point.
TEST(LpbusParser, RandomChunkingProperty) {
  std::mt19937 rng(2024);
  const Bytes s = corrupted_stream(rng, 300, 0.15);
  const RefResult ref = reference_parse(s);
  ASSERT_GT(ref.frames.size(), 200u);
  ASSERT_GT(ref.bad_checksum + ref.bad_terminator + ref.oversize, 20u);
  int runs = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int ncuts = std::uniform_int_distribution<int>(1, trial % 2 == 0 ? 20 : 2000)(rng);
    std::vector<std::size_t> cuts;
    for (int k = 0; k < ncuts; ++k) cuts.push_back(std::uniform_int_distribution<std::size_t>(0, s.size())(rng));
    const ChunkedRun run = feed_at_splits(s, cuts);
    expect_matches_reference(run, ref, s.size());
    ++runs;
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_EQ(runs, 2000);
}

TEST(LpbusParser, EverySingleSplitPointMatchesReference) {
  std::mt19937 rng(7);
  const Bytes s = corrupted_stream(rng, 60, 0.3);
  const RefResult ref = reference_parse(s);
  for (std::size_t cut = 0; cut <= s.size(); ++cut) {
    expect_matches_reference(feed_at_splits(s, {cut}), ref, s.size());
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "first failing cut " << cut;
      break;
    }
  }
}

TEST(LpbusParser, EmptyFeedsChangeNothing) {
  const Bytes f = make_frame(1, 9, Bytes(30, 1));
  lp::Parser p;
  int n = 0;
  p.feed({}, 0, [&](const lp::Frame&) { ++n; });
  p.feed(std::span<const std::uint8_t>(f.data(), 3), 0, [&](const lp::Frame&) { ++n; });
  p.feed({}, 0, [&](const lp::Frame&) { ++n; });  // with a candidate pending
  EXPECT_EQ(p.pending(), 3u);
  p.feed(std::span<const std::uint8_t>(f.data() + 3, f.size() - 3), 0, [&](const lp::Frame&) { ++n; });
  EXPECT_EQ(n, 1);
  EXPECT_EQ(p.stats().bytes_total, f.size());
  expect_accounting(p);
}

TEST(LpbusParser, ZeroCopyFramesPointIntoInput) {
  const Bytes s = make_frame(1, 9, Bytes(16, 3));
  lp::Parser p;
  const std::uint8_t* where = nullptr;
  p.feed(s, 0, [&](const lp::Frame& f) { where = f.payload.data(); });
  EXPECT_EQ(where, s.data() + 7);  // whole frame in the chunk: no copy
}
