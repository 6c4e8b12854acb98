// Capture files (round trip, raw dumps, corruption errors), replay at pace vs fast, recording decorator.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "imurt/capture/capture.hpp"
#include "imurt/transport/replay.hpp"

using namespace imurt;
using namespace imurt::transport;
using namespace imurt::capture;

namespace {

std::string tmp(const std::string& name) {
  return ::testing::TempDir() + "imurt_cap_" + name;
}

std::vector<std::uint8_t> read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
void write_all(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Writes bytes to path and opens r on it.
Status rewrite_and_open(CaptureReader& r, const std::string& path, const std::vector<std::uint8_t>& bytes) {
  write_all(path, bytes);
  return r.open(path);
}

CaptureInfo sample_info() {
  CaptureInfo info;
  lpbus::DataFormat fmt;
  fmt.mask = 0x10005;
  fmt.precision32 = false;
  fmt.radians = true;
  fmt.gyr_i_rad_scale16 = 1000.f;
  info.format = fmt;
  info.stream_rate_hz = 250;
  info.device.model = "LPMS-IG1-RS232";
  info.device.firmware = "2.5.3";
  info.device.serial = "ABC123";
  return info;
}

struct Rec {
  Nanoseconds t;
  std::vector<std::uint8_t> b;
};

std::string write_capture(const std::string& name, const std::vector<Rec>& recs) {
  const std::string path = tmp(name);
  CaptureWriter w;
  const Status opened = w.open(path, sample_info());
  EXPECT_TRUE(opened) << opened.error().message;
  for (const auto& r : recs) EXPECT_TRUE(w.write(r.t, r.b));
  EXPECT_TRUE(w.close());
  return path;
}

}  // namespace

TEST(Capture, RoundTripKeepsHeaderAndRecords) {
  const std::vector<Rec> recs = {{1000, {0x3A, 1, 2}}, {2'000'000, {0x0D, 0x0A}}, {5'000'000'000LL, {9}}};
  const std::string path = write_capture("rt", recs);
  CaptureReader r;
  const Status opened = r.open(path);
  ASSERT_TRUE(opened) << opened.error().message;
  EXPECT_FALSE(r.is_raw_dump());
  ASSERT_TRUE(r.info().format.has_value());
  EXPECT_EQ(r.info().format->mask, 0x10005u);
  EXPECT_FALSE(r.info().format->precision32);
  EXPECT_TRUE(r.info().format->radians);
  EXPECT_FLOAT_EQ(r.info().format->gyr_i_rad_scale16, 1000.f);
  EXPECT_EQ(r.info().stream_rate_hz, 250u);
  EXPECT_EQ(r.info().device.model, "LPMS-IG1-RS232");
  EXPECT_EQ(r.info().device.firmware, "2.5.3");
  EXPECT_EQ(r.info().device.serial, "ABC123");
  for (const auto& rec : recs) {
    Nanoseconds t = 0;
    std::span<const std::uint8_t> b;
    ASSERT_TRUE(r.next(t, b)) << r.error();
    EXPECT_EQ(t, rec.t);
    EXPECT_EQ(std::vector<std::uint8_t>(b.begin(), b.end()), rec.b);
  }
  Nanoseconds t = 0;
  std::span<const std::uint8_t> b;
  EXPECT_FALSE(r.next(t, b));
  EXPECT_TRUE(r.error().empty()) << r.error();
  // exact size: header + 3 record headers + 6 bytes
  EXPECT_EQ(std::filesystem::file_size(path), kCaptureHeaderSize + 3 * 12 + 6);
  std::filesystem::remove(path);
}

TEST(Capture, UpdateInfoRewritesTheHeaderInPlace) {
  const std::string path = tmp("upd");
  CaptureWriter w;
  ASSERT_TRUE(w.open(path, CaptureInfo{}));
  ASSERT_TRUE(w.write(7, std::vector<std::uint8_t>{1, 2, 3}));
  ASSERT_TRUE(w.update_info(sample_info()));
  ASSERT_TRUE(w.write(8, std::vector<std::uint8_t>{4}));
  ASSERT_TRUE(w.close());
  CaptureReader r;
  ASSERT_TRUE(r.open(path));
  ASSERT_TRUE(r.info().format.has_value());
  EXPECT_EQ(r.info().device.model, "LPMS-IG1-RS232");
  Nanoseconds t;
  std::span<const std::uint8_t> b;
  ASSERT_TRUE(r.next(t, b));
  EXPECT_EQ(b.size(), 3u);
  ASSERT_TRUE(r.next(t, b));
  EXPECT_EQ(t, 8);
  EXPECT_FALSE(r.next(t, b));
  EXPECT_TRUE(r.error().empty());
  std::filesystem::remove(path);
}

TEST(Capture, AFileWithoutTheMagicIsARawDump) {
  const std::string path = tmp("raw");
  std::vector<std::uint8_t> bytes(10000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7);
  write_all(path, bytes);
  CaptureReader r;
  ASSERT_TRUE(r.open(path));
  EXPECT_TRUE(r.is_raw_dump());
  EXPECT_FALSE(r.info().format.has_value());
  std::vector<std::uint8_t> got;
  Nanoseconds t = -1;
  std::span<const std::uint8_t> b;
  while (r.next(t, b)) {
    EXPECT_EQ(t, 0);
    got.insert(got.end(), b.begin(), b.end());
  }
  EXPECT_TRUE(r.error().empty());
  EXPECT_EQ(got, bytes);
  std::filesystem::remove(path);
}

TEST(Capture, TruncatedRecordIsAnErrorNamingFileAndOffset) {
  const std::string path = write_capture("trunc", {{1, {1, 2, 3, 4}}, {2, {5, 6, 7, 8, 9, 10}}});
  auto bytes = read_all(path);
  bytes.resize(bytes.size() - 2);  // cut the second record's data
  CaptureReader r;
  ASSERT_TRUE(rewrite_and_open(r, path, bytes));
  Nanoseconds t;
  std::span<const std::uint8_t> b;
  ASSERT_TRUE(r.next(t, b));
  EXPECT_FALSE(r.next(t, b));
  const std::string second = std::to_string(kCaptureHeaderSize + 12 + 4);
  EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("byte " + second), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("truncated"), std::string::npos) << r.error();
  // a record header cut short
  bytes.resize(kCaptureHeaderSize + 12 + 4 + 5);
  ASSERT_TRUE(rewrite_and_open(r, path, bytes));
  ASSERT_TRUE(r.next(t, b));
  EXPECT_FALSE(r.next(t, b));
  EXPECT_NE(r.error().find("truncated record header at byte " + second), std::string::npos) << r.error();
  std::filesystem::remove(path);
}

TEST(Capture, CorruptLengthAndHeaderAreErrors) {
  const std::string path = write_capture("corrupt", {{1, {1, 2, 3, 4}}});
  auto bytes = read_all(path);
  auto bad = bytes;
  bad[kCaptureHeaderSize + 8] = 0xFF;  // length 0x...FF -> > 1 MiB
  bad[kCaptureHeaderSize + 11] = 0x7F;
  CaptureReader r;
  ASSERT_TRUE(rewrite_and_open(r, path, bad));
  Nanoseconds t;
  std::span<const std::uint8_t> b;
  EXPECT_FALSE(r.next(t, b));
  EXPECT_NE(r.error().find("corrupt record at byte " + std::to_string(kCaptureHeaderSize)), std::string::npos)
      << r.error();
  bad = bytes;
  bad[8] = 9;  // version
  Status o = rewrite_and_open(r, path, bad);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("version 9 at byte 8"), std::string::npos) << o.error().message;
  bad = bytes;
  bad[20] = 24;  // precision
  o = rewrite_and_open(r, path, bad);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("byte 20"), std::string::npos) << o.error().message;
  bad = bytes;
  bad.resize(50);  // header cut
  o = rewrite_and_open(r, path, bad);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("truncated capture header"), std::string::npos) << o.error().message;
  EXPECT_EQ(r.error(), o.error().message);  // next() refuses to read on
  o = r.open(tmp("does-not-exist"));
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("does-not-exist"), std::string::npos) << o.error().message;
  EXPECT_EQ(o.error().code, ENOENT);
  std::filesystem::remove(path);
}

TEST(Capture, WriteErrorsNameTheFileAndTheErrnoText) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CaptureWriter w;
  ASSERT_TRUE(w.open("/dev/full", CaptureInfo{}));      // buffered: the header is not on the device yet
  const std::vector<std::uint8_t> big(1u << 16, 0x3A);  // more than the stdio buffer: the write reaches the device
  const Status s = w.write(1, big);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ENOSPC);
  EXPECT_EQ(s.error().message, std::string("cannot write to /dev/full: ") + std::strerror(ENOSPC));
  const Status c = w.close();  // fails too if stdio still holds bytes for the device
  if (!c) {
    EXPECT_NE(c.error().message.find("/dev/full"), std::string::npos) << c.error().message;
  }
  EXPECT_TRUE(w.close());  // closed: nothing left to fail
  const Status n = w.write(2, big);
  ASSERT_FALSE(n);
  EXPECT_NE(n.error().message.find("/dev/full"), std::string::npos) << n.error().message;
}

TEST(ReplayTransport, FastReplaysAtOnceWithRecordedTimes) {
  const std::vector<Rec> recs = {{1'000'000'000, {1, 2}}, {1'100'000'000, {3}}, {1'200'000'000, {4, 5, 6}}};
  const std::string path = write_capture("fast", recs);
  ReplayTransport t(path);
  ASSERT_TRUE(t.open());
  EXPECT_EQ(t.info().stream_rate_hz, 250u);
  std::uint8_t buf[2];  // smaller than a record: chunks are split, times kept
  std::vector<std::pair<Nanoseconds, std::uint8_t>> got;
  const Nanoseconds start = monotonic_now();
  for (;;) {
    const IoResult r = t.read(buf, monotonic_now());
    if (r.status == IoStatus::kEof) break;
    ASSERT_EQ(r.status, IoStatus::kOk);
    for (std::size_t i = 0; i < r.bytes; ++i) got.emplace_back(r.host_time_ns, buf[i]);
  }
  EXPECT_LT(monotonic_now() - start, 50'000'000);
  ASSERT_EQ(got.size(), 6u);
  EXPECT_EQ(got[0], (std::pair<Nanoseconds, std::uint8_t>{1'000'000'000, 1}));
  EXPECT_EQ(got[2], (std::pair<Nanoseconds, std::uint8_t>{1'100'000'000, 3}));
  EXPECT_EQ(got[5], (std::pair<Nanoseconds, std::uint8_t>{1'200'000'000, 6}));
  const std::uint8_t w[] = {1, 2, 3};
  EXPECT_EQ(t.write(w, 0).status, IoStatus::kOk);
  EXPECT_EQ(t.bytes_written_dropped(), 3u);
  std::filesystem::remove(path);
}

TEST(ReplayTransport, PacedReleasesChunksAtRecordedPace) {
  const std::vector<Rec> recs = {{5'000'000'000, {1}}, {5'080'000'000, {2}}, {5'160'000'000, {3}}};
  const std::string path = write_capture("paced", recs);
  ReplayTransport t(path, ReplayTransport::Options{true, 921600});
  ASSERT_TRUE(t.open());
  std::uint8_t buf[8];
  std::vector<Nanoseconds> arrival;
  const Nanoseconds start = monotonic_now();
  int timeouts = 0;
  for (;;) {
    const IoResult r = t.read(buf, monotonic_now() + 30'000'000);  // shorter than the spacing: timeouts happen
    if (r.status == IoStatus::kEof) break;
    if (r.status == IoStatus::kTimeout) {
      ++timeouts;
      continue;
    }
    ASSERT_EQ(r.status, IoStatus::kOk);
    arrival.push_back(monotonic_now() - start);
  }
  ASSERT_EQ(arrival.size(), 3u);
  EXPECT_LT(arrival[0], 20'000'000);
  EXPECT_GE(arrival[1], 79'000'000);
  EXPECT_GE(arrival[2], 159'000'000);
  EXPECT_LT(arrival[2], 400'000'000);
  EXPECT_GT(timeouts, 0);
  std::filesystem::remove(path);
}

TEST(ReplayTransport, CorruptCaptureReportsAnError) {
  const std::string path = write_capture("rpl_corrupt", {{1, {1, 2, 3}}, {2, {4, 5, 6}}});
  auto bytes = read_all(path);
  bytes.resize(bytes.size() - 1);
  write_all(path, bytes);
  ReplayTransport t(path);
  ASSERT_TRUE(t.open());
  std::uint8_t buf[16];
  EXPECT_EQ(t.read(buf, 0).status, IoStatus::kOk);
  const IoResult r = t.read(buf, 0);
  EXPECT_EQ(r.status, IoStatus::kError);
  EXPECT_NE(t.error().find("truncated record"), std::string::npos) << t.error();
  ReplayTransport missing(tmp("nope"));
  const Status o = missing.open();
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("nope"), std::string::npos);
  EXPECT_EQ(o.error().code, ENOENT);
  EXPECT_FALSE(missing.is_open());
  std::filesystem::remove(path);
}

TEST(RecordingTransport, AFailedWriteStopsRecordingButNotTheSession) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::vector<std::uint8_t> big(1u << 16, 0x3A);
  const std::string src = write_capture("rec_full_src", {{10, big}, {20, {1, 2}}});
  ReplayTransport inner(src);
  CaptureWriter w;
  ASSERT_TRUE(w.open("/dev/full", CaptureInfo{}));
  RecordingTransport rec(inner, w);
  ASSERT_TRUE(rec.open());
  rec.set_recording(true);
  std::vector<std::uint8_t> buf(big.size());
  std::size_t got = 0;
  for (IoResult r = rec.read(buf, 0); r.status == IoStatus::kOk; r = rec.read(buf, 0)) got += r.bytes;
  EXPECT_EQ(got, big.size() + 2);  // every byte still reached the session
  ASSERT_FALSE(rec.write_status());
  EXPECT_EQ(rec.write_status().error().code, ENOSPC);
  EXPECT_NE(rec.write_status().error().message.find("/dev/full"), std::string::npos);
  EXPECT_EQ(rec.bytes_recorded(), 0u);
  (void)w.close();
  std::filesystem::remove(src);
}

TEST(RecordingTransport, RecordsWhatWasReadOnlyWhileOn) {
  const std::vector<Rec> recs = {{10, {1, 2}}, {20, {3, 4}}, {30, {5}}};
  const std::string src = write_capture("rec_src", recs);
  const std::string dst = tmp("rec_dst");
  ReplayTransport inner(src);
  CaptureWriter w;
  ASSERT_TRUE(w.open(dst, CaptureInfo{}));
  RecordingTransport rec(inner, w);
  ASSERT_TRUE(rec.open());
  std::uint8_t buf[16];
  ASSERT_EQ(rec.read(buf, 0).status, IoStatus::kOk);  // not recorded: recording is off
  rec.set_recording(true);
  while (rec.read(buf, 0).status == IoStatus::kOk) {
  }
  EXPECT_EQ(rec.bytes_recorded(), 3u);
  EXPECT_TRUE(rec.write_status());
  ASSERT_TRUE(w.update_info(sample_info()));
  ASSERT_TRUE(w.close());
  CaptureReader r;
  const Status opened = r.open(dst);
  ASSERT_TRUE(opened) << opened.error().message;
  Nanoseconds t;
  std::span<const std::uint8_t> b;
  ASSERT_TRUE(r.next(t, b));
  EXPECT_EQ(t, 20);
  EXPECT_EQ(std::vector<std::uint8_t>(b.begin(), b.end()), (std::vector<std::uint8_t>{3, 4}));
  ASSERT_TRUE(r.next(t, b));
  EXPECT_EQ(t, 30);
  EXPECT_FALSE(r.next(t, b));
  EXPECT_EQ(rec.name(), "replay:" + src);
  std::filesystem::remove(src);
  std::filesystem::remove(dst);
}
