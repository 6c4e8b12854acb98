// Replay fixtures (recorded by `imurt record` against `imurt sim`, fixtures/make_fixtures.sh): decoding through the
// session, parser, clock mapper and corrector gives the committed samples, every time; 16-bit, 32-bit, faults.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "imurt/capture/capture.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/transport/replay.hpp"

using namespace imurt;

namespace {

const std::string kDir = std::string(IMURT_SOURCE_DIR) + "/tests/replay/driver/fixtures/";

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Decoded {
  std::string csv;
  std::vector<ImuSample> samples;
  session::SessionStats stats;
  bool ok = false;
};

Decoded decode(const std::string& path, bool paced = false, const pipeline::ImuPipelineConfig* override_cfg = nullptr) {
  Decoded d;
  transport::ReplayTransport probe(path);
  EXPECT_TRUE(probe.open());
  pipeline::ImuPipelineConfig cfg;
  if (override_cfg) {
    cfg = *override_cfg;
  } else {
    EXPECT_TRUE(probe.info().format.has_value()) << path;
    if (probe.info().format) cfg.session.format = *probe.info().format;
    cfg.session.stream_rate_hz = probe.info().stream_rate_hz;
  }
  cfg.session.configure = false;
  cfg.session.reconnect = false;
  transport::ReplayTransport t(path, transport::ReplayTransport::Options{paced, 921600});
  d.csv = std::string(pipeline::kEurocCsvHeader) + "\n";
  char line[256];
  pipeline::InlineImuPipeline p(t, cfg, [&](const ImuSample& s) {
    d.csv.append(line, pipeline::format_euroc_line(s, line, sizeof line));
    d.samples.push_back(s);
  });
  const Status r = p.run();
  d.ok = r && t.error().empty();
  d.stats = p.session().stats();
  return d;
}

}  // namespace

class ReplayFixture : public ::testing::TestWithParam<const char*> {};

TEST_P(ReplayFixture, DecodesToTheCommittedSamplesEveryTime) {
  const std::string cap = kDir + GetParam() + ".cap";
  const std::string expected = read_text(kDir + GetParam() + ".csv");
  ASSERT_FALSE(expected.empty()) << "missing " << kDir << GetParam() << ".csv";
  const Decoded a = decode(cap);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.csv, expected);
  const Decoded b = decode(cap);
  EXPECT_EQ(b.csv, a.csv);
  EXPECT_GT(a.samples.size(), 80u);
  EXPECT_EQ(a.stats.decode_errors, 0u);
  for (std::size_t i = 1; i < a.samples.size(); ++i) {
    EXPECT_GT(a.samples[i].sequence, a.samples[i - 1].sequence);
    EXPECT_GT(a.samples[i].sensor_time_ns, a.samples[i - 1].sensor_time_ns);
    EXPECT_LE(a.samples[i].sensor_time_ns, a.samples[i].host_time_ns);
    EXPECT_TRUE(a.samples[i].flags & kFlagCorrected);
    // a static sensor: |a| near g
    const double g = std::sqrt(a.samples[i].acc[0] * a.samples[i].acc[0] + a.samples[i].acc[1] * a.samples[i].acc[1] +
                               a.samples[i].acc[2] * a.samples[i].acc[2]);
    EXPECT_NEAR(g, 9.81, 0.6) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, ReplayFixture, ::testing::Values("static32", "static16", "faults32"));

TEST(ReplayFixtures, HeadersDescribeTheRecordedFormat) {
  capture::CaptureReader r;
  ASSERT_TRUE(r.open(kDir + "static16.cap")) << r.error();
  ASSERT_TRUE(r.info().format.has_value());
  EXPECT_FALSE(r.info().format->precision32);
  EXPECT_TRUE(r.info().format->radians);
  EXPECT_EQ(r.info().format->mask, 0x10005u);
  EXPECT_EQ(r.info().stream_rate_hz, 100u);
  EXPECT_FALSE(r.info().device.model.empty());
  ASSERT_TRUE(r.open(kDir + "static32.cap")) << r.error();
  EXPECT_TRUE(r.info().format->precision32);
}

TEST(ReplayFixtures, CleanFixturesHaveNoFaultsAndSixteenBitKeepsCounts) {
  const Decoded d16 = decode(kDir + "static16.cap");
  EXPECT_EQ(d16.stats.parser.bad_checksum + d16.stats.parser.bad_terminator + d16.stats.parser.oversize_length, 0u);
  EXPECT_EQ(d16.stats.gaps, 0u);
  for (const auto& s : d16.samples) {
    EXPECT_TRUE(s.flags & kFlagRawCounts);
    EXPECT_NEAR(s.acc[2], s.acc_counts[2] / 1000.0 * kStandardGravity, 1e-4);
  }
  const Decoded d32 = decode(kDir + "static32.cap");
  EXPECT_EQ(d32.stats.parser.bytes_skipped, 0u);
  EXPECT_EQ(d32.stats.gaps, 0u);
}

TEST(ReplayFixtures, FaultFixtureCountsResyncsAndGaps) {
  const Decoded d = decode(kDir + "faults32.cap");
  EXPECT_GT(d.stats.parser.bad_checksum + d.stats.parser.bad_terminator + d.stats.parser.oversize_length, 0u);
  EXPECT_GT(d.stats.parser.bytes_skipped, 0u);
  EXPECT_GT(d.stats.gaps, 0u);
  std::uint64_t flagged = 0, holes = 0;
  for (std::size_t i = 1; i < d.samples.size(); ++i) {
    const bool gap = d.samples[i].flags & kFlagGapBefore;
    flagged += gap;
    holes += d.samples[i].sequence - d.samples[i - 1].sequence - 1;
    EXPECT_EQ(gap, d.samples[i].sequence - d.samples[i - 1].sequence > 1) << i;
  }
  EXPECT_EQ(flagged, d.stats.gaps);
  EXPECT_EQ(holes, d.stats.samples_missing);
}

TEST(ReplayFixtures, RawDumpOfTheSameBytesGivesTheSameValues) {
  // Strip the capture to its bytes: a raw dump (no header, no times) decodes to the same values given the format.
  capture::CaptureReader r;
  ASSERT_TRUE(r.open(kDir + "static32.cap"));
  const lpbus::DataFormat fmt = *r.info().format;
  const std::string raw = ::testing::TempDir() + "imurt_static32.raw";
  {
    std::ofstream f(raw, std::ios::binary);
    Nanoseconds t;
    std::span<const std::uint8_t> b;
    while (r.next(t, b)) f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }
  pipeline::ImuPipelineConfig cfg;
  cfg.session.format = fmt;
  cfg.session.stream_rate_hz = 0;
  const Decoded dump = decode(raw, false, &cfg);
  const Decoded cap = decode(kDir + "static32.cap");
  ASSERT_EQ(dump.samples.size(), cap.samples.size());
  for (std::size_t i = 0; i < dump.samples.size(); ++i) {
    EXPECT_EQ(dump.samples[i].acc, cap.samples[i].acc);
    EXPECT_EQ(dump.samples[i].gyr, cap.samples[i].gyr);
    EXPECT_EQ(dump.samples[i].sensor_time_ns, static_cast<Nanoseconds>(dump.samples[i].sensor_ticks) * 2'000'000);
    EXPECT_EQ(dump.samples[i].host_time_ns, 0);
  }
  std::remove(raw.c_str());
}

TEST(ReplayFixtures, PacedReplayTakesTheRecordedTimeAndGivesTheSameSamples) {
  const Nanoseconds t0 = monotonic_now();
  const Decoded paced = decode(kDir + "static16.cap", true);
  const Nanoseconds took = monotonic_now() - t0;
  EXPECT_GT(took, 800'000'000);  // ~1 s recorded
  EXPECT_LT(took, 5'000'000'000);
  EXPECT_EQ(paced.csv, read_text(kDir + "static16.csv"));
}

TEST(ReplayCli, ImurtReplayWritesTheSameCsvAndFailsClearlyOnARawDumpWithoutFormat) {
  const std::string out = ::testing::TempDir() + "imurt_replay_cli.csv";
  const std::string cmd = std::string(IMURT_CLI) + " replay " + kDir + "faults32.cap --csv " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_EQ(read_text(out), read_text(kDir + "faults32.csv"));
  std::remove(out.c_str());
  const std::string raw = ::testing::TempDir() + "imurt_raw_no_fmt.bin";
  {
    std::ofstream f(raw, std::ios::binary);
    f << "\x3A\x01\x00\x09\x00";
  }
  const std::string cmd2 = std::string(IMURT_CLI) + " replay " + raw + " 2>&1";
  FILE* p = popen(cmd2.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[512] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, p);
  const int rc = pclose(p);
  EXPECT_NE(rc, 0);
  EXPECT_NE(std::string(buf, n).find("imurt replay: error: " + raw + " is a raw byte dump"), std::string::npos)
      << std::string(buf, n);
  std::remove(raw.c_str());
}

TEST(ReplayFixtures, FixedPointCorrectorAgreesWithTheFloatPathOnSixteenBitData) {
  // The same capture through the float and the fixed-point corrector stage, with a non-trivial calibration.
  transport::ReplayTransport probe(kDir + "static16.cap");
  ASSERT_TRUE(probe.open());
  ASSERT_TRUE(probe.info().format.has_value());
  pipeline::ImuPipelineConfig cfg;
  cfg.session.format = *probe.info().format;
  cfg.session.stream_rate_hz = probe.info().stream_rate_hz;
  cfg.calibration.acc.T << 1, -0.01, 0.02, 0, 1, -0.005, 0, 0, 1;
  cfg.calibration.acc.K << 1.01, 0.99, 1.002;
  cfg.calibration.acc.b << 0.1, -0.2, 0.05;
  cfg.calibration.gyr.T << 1, 0.003, -0.002, 0.001, 1, 0.004, -0.002, 0.001, 1;
  cfg.calibration.gyr.K << 0.98, 1.03, 1.0;
  cfg.calibration.gyr.b << 0.01, -0.02, 0.003;
  const Decoded flt = decode(kDir + "static16.cap", false, &cfg);
  cfg.corrector = corrector::CorrectorKind::kFixed;
  const Decoded fix = decode(kDir + "static16.cap", false, &cfg);
  ASSERT_TRUE(flt.ok && fix.ok);
  ASSERT_EQ(flt.samples.size(), fix.samples.size());
  ASSERT_GT(fix.samples.size(), 50u);
  for (std::size_t i = 0; i < fix.samples.size(); ++i) {
    const ImuSample& a = flt.samples[i];
    const ImuSample& b = fix.samples[i];
    ASSERT_TRUE(b.flags & kFlagFixedPoint) << i;
    ASSERT_FALSE(a.flags & kFlagFixedPoint) << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.acc[k], b.acc[k], 1e-4) << i;  // float rounding of ~10 m/s^2, plus 1e-5 output LSB
      EXPECT_NEAR(a.gyr[k], b.gyr[k], 1e-5) << i;
    }
  }
}
