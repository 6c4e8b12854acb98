// Readers: imu_tk ASCII, EuRoC CSV, LPBUS captures and raw dumps; errors name file, line and column.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "imurt/capture/capture.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/readers/readers.hpp"
#include "temp_files.hpp"

namespace fs = std::filesystem;
using namespace imurt;
using namespace imurt::readers;

namespace {

std::string tmp_path(const std::string& name) {
  return test::temp_path("imurt_readers", name);
}

using test::write_text;

std::vector<TimedSample> read_all(const ReadOptions& o, Status& status, ReadStats* st = nullptr) {
  std::vector<TimedSample> v;
  status = for_each_sample(
      o,
      [&](const TimedSample& s) {
        v.push_back(s);
        return true;
      },
      st);
  return v;
}

ReadOptions imu_tk(const std::string& acc, const std::string& gyr) {
  ReadOptions o;
  o.format = InputFormat::kImuTk;
  o.acc_path = acc;
  o.gyr_path = gyr;
  return o;
}

void expect_error(const ReadOptions& o, std::initializer_list<std::string> needles) {
  Status status;
  read_all(o, status);
  ASSERT_FALSE(status);
  const std::string& err = status.error().message;
  for (const auto& n : needles) EXPECT_NE(err.find(n), std::string::npos) << "missing '" << n << "' in: " << err;
}

const std::string kEurocHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
    "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

}  // namespace

TEST(ImuTkReader, ReadsBothFilesWithCommentsCrlfAndNoFinalNewline) {
  const std::string a = tmp_path("acc.txt"), g = tmp_path("gyr.txt");
  write_text(a,
             "% imu_tk acc\r\n   2.9840000e-02   3.3108000e+04   3.3329000e+04   3.6429000e+04\r\n\r\n"
             "0.04 +1 -2 3e2\r\n0.05\t4\t5\t6");
  write_text(g, "# gyro\n0.02984 10 20 30\n0.04 11 21 31\n0.05 12 22 32\n");
  Status status;
  ReadStats st;
  const auto v = read_all(imu_tk(a, g), status, &st);
  ASSERT_TRUE(status) << status.error().message;
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(st.samples, 3u);
  EXPECT_EQ(st.lines_skipped, 3u);
  EXPECT_EQ(v[0].t_ns, 29'840'000);
  EXPECT_EQ(v[0].acc, Eigen::Vector3d(33108, 33329, 36429));
  EXPECT_EQ(v[0].gyr, Eigen::Vector3d(10, 20, 30));
  EXPECT_EQ(v[1].acc, Eigen::Vector3d(1, -2, 300));
  EXPECT_EQ(v[2].t_ns, 50'000'000);
  EXPECT_EQ(v[2].acc, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(v[2].gyr, Eigen::Vector3d(12, 22, 32));
  EXPECT_TRUE(v[2].has_acc && v[2].has_gyr);
}

TEST(ImuTkReader, AccOnly) {
  const std::string a = tmp_path("acc_only.txt");
  write_text(a, "0 1 2 3\n0.01 4 5 6\n");
  const auto rec = read_recording(imu_tk(a, ""));
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(rec->t_ns.size(), 2u);
  EXPECT_EQ(rec->acc.size(), 2u);
  EXPECT_TRUE(rec->gyr.empty());
}

// Rule 8: a time equal to the previous one (printed coarser than the period) is accepted and counted, with the line
// of the first; only a step back is an error (ErrorsNameFileLineAndColumn).
TEST(ImuTkReader, RepeatedTimesAreAcceptedAndCounted) {
  const std::string a = tmp_path("rep_acc.txt"), g = tmp_path("rep_gyr.txt");
  write_text(a, "# coarse clock\n0.00 1 2 3\n0.00 1 2 3\n0.02 1 2 3\n0.02 1 2 3\n0.04 1 2 3\n");
  write_text(g, "0.00 1 2 3\n0.00 1 2 3\n0.02 1 2 3\n0.02 1 2 3\n0.04 1 2 3\n");
  Status status;
  ReadStats st;
  const auto v = read_all(imu_tk(a, g), status, &st);
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_EQ(v.size(), 5u);
  EXPECT_EQ(st.time_repeats, 2u);
  EXPECT_EQ(st.first_repeat_line, 3u);
  const std::string e = tmp_path("rep.csv");
  write_text(e, kEurocHeader + "\n0,0,0,0,0,0,9.8\n10000000,0,0,0,0,0,9.8\n10000000,0,0,0,0,0,9.8\n");
  ReadOptions o;
  o.format = InputFormat::kEuroc;
  o.acc_path = e;
  ReadStats se;
  read_all(o, status, &se);
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_EQ(se.time_repeats, 1u);
  EXPECT_EQ(se.first_repeat_line, 4u);
}

TEST(ImuTkReader, ErrorsNameFileLineAndColumn) {
  const std::string a = tmp_path("a.txt"), g = tmp_path("g.txt");
  write_text(g, "0 1 2 3\n0.01 1 2 3\n0.02 1 2 3\n");
  write_text(a, "0 1 2 3\n0.01 1 x 3\n0.02 1 2 3\n");
  expect_error(imu_tk(a, g), {a, "line 2", "column 3", "'x'"});
  write_text(a, "0 1 2 3\n0.01 1 2\n0.02 1 2 3\n");
  expect_error(imu_tk(a, g), {a, "line 2", "column 4", "end of line"});
  write_text(a, "0 1 2 3\n0.01 1 2 3 4\n0.02 1 2 3\n");
  expect_error(imu_tk(a, g), {a, "line 2", "5th column"});
  write_text(a, "0 1 2 3\n0.011 1 2 3\n0.02 1 2 3\n");
  expect_error(imu_tk(a, g), {a, g, "timestamps differ", "line 2"});
  write_text(a, "0 1 2 3\n0.01 1 2 3\n");
  expect_error(imu_tk(a, g), {a, "ends after line 2", g, "line 3"});
  write_text(a, "0 1 2 3\n0.01 1 2 3\n0.02 1 2 3\n0.03 1 2 3\n");
  expect_error(imu_tk(a, g), {g, "ends after line 3", a, "line 4"});
  write_text(a, "0.01 1 2 3\n0.0 1 2 3\n");
  expect_error(imu_tk(a, ""), {a, "line 2", "backwards"});
  write_text(a, "0 1 nan 3\n");
  expect_error(imu_tk(a, ""), {a, "line 1", "finite"});
  expect_error(imu_tk(tmp_path("missing.txt"), ""), {"missing.txt", "cannot open"});
}

TEST(ImuTkReader, StopsEarlyWithoutError) {
  const std::string a = tmp_path("stop.txt");
  write_text(a, "0 1 2 3\n0.01 4 5 6\n0.02 7 8 9\n");
  int n = 0;
  const Status status = for_each_sample(imu_tk(a, ""), [&](const TimedSample&) { return ++n < 2; });
  EXPECT_TRUE(status) << status.error().message;
  EXPECT_EQ(n, 2);
}

TEST(EurocReader, ReadsHeaderCrlfAndColumnOrder) {
  const std::string p = tmp_path("imu.csv");
  write_text(p, kEurocHeader +
                    "\r\n1403636579758555392,-0.099134701513277898,0.14730578886832138,0.02722713633111154,"
                    "8.1476917083333333,-0.37592158333333331,-2.4026292499999999\r\n"
                    "1403636579763555584, 0.1, 0.2, 0.3, 1, 2, 3\r\n");
  ReadOptions o;
  o.format = InputFormat::kEuroc;
  o.acc_path = p;
  Status status;
  const auto v = read_all(o, status);
  ASSERT_TRUE(status) << status.error().message;
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].t_ns, 1403636579758555392LL);
  EXPECT_DOUBLE_EQ(v[0].gyr(0), -0.099134701513277898);
  EXPECT_DOUBLE_EQ(v[0].acc(2), -2.4026292499999999);
  EXPECT_EQ(v[1].gyr, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(v[1].acc, Eigen::Vector3d(1, 2, 3));
  // Columns are found by name: acc before gyro works too.
  write_text(p,
             "#timestamp [ns],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2],w_RS_S_x [rad s^-1],"
             "w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n5,1,2,3,0.1,0.2,0.3\n");
  const auto w = read_all(o, status);
  ASSERT_TRUE(status) << status.error().message;
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].acc, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(w[0].gyr, Eigen::Vector3d(0.1, 0.2, 0.3));
  // Without a header: the standard order.
  write_text(p, "7,0.1,0.2,0.3,1,2,3\n");
  const auto x = read_all(o, status);
  ASSERT_TRUE(status) << status.error().message;
  ASSERT_EQ(x.size(), 1u);
  EXPECT_EQ(x[0].t_ns, 7);
  EXPECT_EQ(x[0].acc, Eigen::Vector3d(1, 2, 3));
}

TEST(EurocReader, ErrorsNameLineAndColumn) {
  const std::string p = tmp_path("bad.csv");
  ReadOptions o;
  o.format = InputFormat::kEuroc;
  o.acc_path = p;
  write_text(p, kEurocHeader + "\n1,0,0,0,1,2,3\n2,0,0,zz,1,2,3\n");
  expect_error(o, {p, "line 3", "column 4", "'zz'"});
  write_text(p, kEurocHeader + "\n1,0,0,0,1,2\n");
  expect_error(o, {p, "line 2", "column 7", "missing value"});
  write_text(p, kEurocHeader + "\n1,0,0,0,1,2,3,4\n");
  expect_error(o, {p, "line 2", "column 7", "unexpected text after the last value"});
  write_text(p, kEurocHeader + "\n1.5,0,0,0,1,2,3\n");
  expect_error(o, {p, "line 2", "column 1", "integer timestamp"});
  write_text(p, "#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y\n");
  expect_error(o, {p, "header lacks column 'a_RS_S_z'"});
  write_text(p, kEurocHeader + "\n10,0,0,0,1,2,3\n5,0,0,0,1,2,3\n");
  expect_error(o, {p, "line 3", "backwards"});
}

namespace {

// Writes a capture of one frame per entry of `ticks`: acc raw + gyro I raw (frame nan_at with a NaN acc x and
// frame inf_at with an infinite gyro z, valid frames on the wire).
std::string write_capture_ticks(const std::string& name, bool precision32, const std::vector<std::uint32_t>& ticks,
                                bool raw_dump, int nan_at = -1, int inf_at = -1) {
  const int n = static_cast<int>(ticks.size());
  lpbus::DataFormat fmt;
  fmt.mask = (1u << lpbus::kAccRaw) | (1u << lpbus::kGyrIRaw);
  fmt.precision32 = precision32;
  fmt.radians = false;
  const std::string p = tmp_path(name);
  capture::CaptureWriter w;
  std::FILE* raw = nullptr;
  if (raw_dump) {
    raw = std::fopen(p.c_str(), "wb");
    EXPECT_NE(raw, nullptr);
  } else {
    capture::CaptureInfo info;
    info.format = fmt;
    info.stream_rate_hz = 500;
    const Status opened = w.open(p, info);
    EXPECT_TRUE(opened) << opened.error().message;
  }
  std::vector<std::uint8_t> payload(512), frame(lpbus::kMaxFrameSize);
  for (int i = 0; i < n; ++i) {
    lpbus::ImuData d;
    d.timestamp_ticks = ticks[static_cast<std::size_t>(i)];
    d.present = fmt.mask;
    for (int k = 0; k < 3; ++k) {
      d.value[lpbus::kAccRaw][static_cast<std::size_t>(k)] = 0.001f * static_cast<float>(i + k);  // g
      d.value[lpbus::kGyrIRaw][static_cast<std::size_t>(k)] = 1.5f * static_cast<float>(k - i);   // deg/s
    }
    if (i == nan_at) d.value[lpbus::kAccRaw][0] = std::numeric_limits<float>::quiet_NaN();
    if (i == inf_at) d.value[lpbus::kGyrIRaw][2] = std::numeric_limits<float>::infinity();
    const std::size_t np = lpbus::encode_data(d, fmt, payload);
    EXPECT_EQ(np, lpbus::data_payload_size(fmt));
    const std::size_t nf = lpbus::encode(1, static_cast<std::uint16_t>(lpbus::Command::kGetImuData),
                                         std::span<const std::uint8_t>(payload.data(), np), frame);
    EXPECT_GT(nf, 0u);
    if (raw_dump)
      std::fwrite(frame.data(), 1, nf, raw);
    else
      EXPECT_TRUE(w.write(1000 + i, std::span<const std::uint8_t>(frame.data(), nf)));
  }
  if (raw_dump)
    std::fclose(raw);
  else
    EXPECT_TRUE(w.close());
  return p;
}

// Writes a capture of n frames, ticks starting at start_ticks (wrapping past 2^32).
std::string write_capture(const std::string& name, bool precision32, std::uint32_t start_ticks, int n, bool raw_dump) {
  std::vector<std::uint32_t> ticks(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) ticks[static_cast<std::size_t>(i)] = start_ticks + static_cast<std::uint32_t>(i);
  return write_capture_ticks(name, precision32, ticks, raw_dump);
}

// Reading options for the capture file at path.
ReadOptions capture_options(const std::string& path) {
  ReadOptions o;
  o.format = InputFormat::kCapture;
  o.acc_path = path;
  return o;
}

// A 32-bit data format with the given output mask.
lpbus::DataFormat format32(std::uint32_t mask) {
  lpbus::DataFormat fmt;
  fmt.mask = mask;
  fmt.precision32 = true;
  return fmt;
}

// Sensor times of the samples read, without the plausibility checks: these tests are about the tick unwrapping of
// the frames that reach it (the checks drop a repeated count, an out-of-order one and the first frame of a reset
// whose next frame is dropped before that: StreamCheck's tests and CaptureReader.PlausibilityChecksDrop...).
std::vector<std::int64_t> capture_times(const std::vector<std::uint32_t>& ticks, ReadStats* st = nullptr) {
  ReadOptions o = capture_options(write_capture_ticks("ticks.cap", true, ticks, false));
  o.plausibility_checks = false;
  Status status;
  std::vector<std::int64_t> t;
  for (const auto& s : read_all(o, status, st)) t.push_back(s.t_ns / lpbus::kTickNs);
  EXPECT_TRUE(status) << status.error().message;
  return t;
}

}  // namespace

// Sensor time of a capture (calibration recordings: the multi-pose gyro integration takes dt from it).
// Wrap at 2^32, at 100 Hz (5 ticks per sample): continuous.
TEST(CaptureReader, TicksContinueAcrossTheWrap) {
  const std::vector<std::int64_t> want{0xFFFFFFF6ll, 0xFFFFFFFBll, 0x100000000ll, 0x100000005ll, 0x10000000All};
  EXPECT_EQ(capture_times({0xFFFFFFF6u, 0xFFFFFFFBu, 0u, 5u, 10u}), want);
}

// A sensor reset (large backwards jump): time advances by the last step, so dt stays the sample period, and
// continues from there; a duplicate tick (step 0) does not change that step.
TEST(CaptureReader, TicksAfterASensorResetAdvanceByTheLastStep) {
  const std::vector<std::int64_t> want{1'000'000, 1'000'005, 1'000'005, 1'000'010, 1'000'015, 1'000'020};
  ReadStats st;
  EXPECT_EQ(capture_times({1'000'000u, 1'000'005u, 1'000'005u, 3u, 8u, 13u}, &st), want);
  EXPECT_EQ(st.sensor_resets, 1u);
  EXPECT_EQ(st.ticks_out_of_order, 0u);
}

// Since the reader uses lpbus::TickUnwrapper (as the live driver does): a reset from a high count, which modulo 2^32
// looks like a forward jump of more than 1 h, is a reset too (it used to add that jump, days of time), and a step
// back of less than 1 s repeats the previous time and continues from the newest ticks (it used to advance by the last
// step and then count the step from the older ticks, a jump ahead).
TEST(CaptureReader, TicksOfAResetFromAHighCountAndOutOfOrderTicks) {
  ReadStats st;
  const std::vector<std::int64_t> want_high{3'000'000'000ll, 3'000'000'005ll, 3'000'000'010ll, 3'000'000'015ll};
  EXPECT_EQ(capture_times({3'000'000'000u, 3'000'000'005u, 0u, 5u}, &st), want_high);
  EXPECT_EQ(st.sensor_resets, 1u);
  ReadStats so;
  const std::vector<std::int64_t> want_ooo{1000, 1005, 1005, 1010};
  EXPECT_EQ(capture_times({1000u, 1005u, 995u, 1010u}, &so), want_ooo);
  EXPECT_EQ(so.ticks_out_of_order, 1u);
  EXPECT_EQ(so.sensor_resets, 0u);
}

// A float32 payload can carry NaN/inf bits that pass the 16-bit checksum: such a frame is no measurement. It is
// dropped and counted (frames_bad, non_finite), the frames around it are read.
// The session's plausibility checks (lpbus/plausibility.hpp) apply to captures too, with the header's rate (500 Hz
// here, one count per sample): a frame whose timestamp is out of the stream (a corruption the checksum let through)
// and a repeated count are dropped and counted (implausible, in frames_bad); without the checks both are samples.
TEST(CaptureReader, PlausibilityChecksDropFramesOutOfTheStream) {
  const std::vector<std::uint32_t> ticks{1000u, 1001u, 1002u, 77'777'777u, 1004u, 1005u, 1005u, 1006u, 1007u};
  ReadOptions o = capture_options(write_capture_ticks("implausible.cap", true, ticks, false));
  Status status;
  ReadStats st;
  std::vector<std::int64_t> t;
  for (const auto& s : read_all(o, status, &st)) t.push_back(s.t_ns / lpbus::kTickNs);
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_EQ(t, (std::vector<std::int64_t>{1000, 1001, 1002, 1004, 1005, 1006, 1007}));
  EXPECT_EQ(st.implausible, 2u);
  EXPECT_EQ(st.frames_bad, 2u);
  EXPECT_EQ(st.samples, 7u);

  o.plausibility_checks = false;
  ReadStats off;
  EXPECT_EQ(read_all(o, status, &off).size(), ticks.size());
  EXPECT_EQ(off.implausible, 0u);
}

TEST(CaptureReader, NonFiniteValuesAreDroppedAndCounted) {
  const ReadOptions o = capture_options(write_capture_ticks("nan.cap", true, {10u, 15u, 20u, 25u, 30u}, false, 1, 3));
  ReadStats st;
  Status status;
  const auto got = read_all(o, status, &st);
  ASSERT_TRUE(status) << status.error().message;
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(st.non_finite, 2u);
  EXPECT_EQ(st.frames_bad, 2u);
  EXPECT_EQ(got[1].t_ns, 20 * lpbus::kTickNs);
  for (const auto& s : got) EXPECT_TRUE(s.acc.allFinite() && s.gyr.allFinite());
}

TEST(CaptureReader, DecodesAndUnwrapsTicks) {
  for (bool p32 : {true, false}) {
    const std::uint32_t start = 0xFFFFFFF0u;  // wraps after 16 frames
    const std::string p = write_capture(p32 ? "c32.cap" : "c16.cap", p32, start, 40, false);
    Status status;
    ReadStats st;
    const auto v = read_all(capture_options(p), status, &st);
    ASSERT_TRUE(status) << status.error().message;
    ASSERT_EQ(v.size(), 40u);
    EXPECT_EQ(st.frames_bad, 0u);
    for (std::size_t i = 0; i < v.size(); ++i) {
      EXPECT_EQ(v[i].t_ns, (static_cast<std::int64_t>(start) + static_cast<std::int64_t>(i)) * lpbus::kTickNs) << i;
      EXPECT_TRUE(v[i].has_acc && v[i].has_gyr);
      const double tol_a = p32 ? 1e-6 : 1e-9;
      EXPECT_NEAR(v[i].acc(1), 0.001 * static_cast<double>(i + 1) * kStandardGravity, tol_a + 1e-6) << i;
      EXPECT_NEAR(v[i].gyr(2), 1.5 * (2.0 - static_cast<double>(i)) * kDegToRad, 1e-5) << i;
    }
  }
}

TEST(CaptureReader, RawDumpNeedsTheDataFormat) {
  const std::string p = write_capture("raw.bin", true, 100, 10, true);
  ReadOptions o = capture_options(p);
  expect_error(o, {p, "data format"});
  lpbus::DataFormat fmt = format32((1u << lpbus::kAccRaw) | (1u << lpbus::kGyrIRaw));
  o.data_format = fmt;
  Status status;
  const auto v = read_all(o, status);
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_EQ(v.size(), 10u);
  EXPECT_EQ(v[3].t_ns, 103 * lpbus::kTickNs);
  // The wrong format: every frame mismatches, which is an error naming both sizes.
  fmt.mask |= 1u << lpbus::kQuaternion;
  o.data_format = fmt;
  expect_error(o, {p, "payload bytes", "implies"});
}

TEST(FormatGuess, FromContent) {
  const std::string a = tmp_path("g_acc.mat"), e = tmp_path("g_imu.csv");
  write_text(a, "   2.9840000e-02   3.3108000e+04   3.3329000e+04   3.6429000e+04\n");
  write_text(e, kEurocHeader + "\n1,0,0,0,1,2,3\n");
  EXPECT_EQ(guess_input_format(a), InputFormat::kImuTk);
  EXPECT_EQ(guess_input_format(e), InputFormat::kEuroc);
  EXPECT_EQ(guess_input_format(write_capture("g.cap", true, 0, 3, false)), InputFormat::kCapture);
  EXPECT_EQ(parse_input_format("imu_tk"), InputFormat::kImuTk);
  EXPECT_EQ(parse_input_format("euroc"), InputFormat::kEuroc);
  EXPECT_EQ(parse_input_format("capture"), InputFormat::kCapture);
  EXPECT_FALSE(parse_input_format("csv").has_value());
}

// Real third-party data (../shared/data/external): the imu_tk Xsens recording and the LPMS-CU3 raw stream.
TEST(ExternalData, ImuTkXsensRecording) {
  const fs::path dir = fs::path(IMURT_EXTERNAL_DATA_DIR) / "imu_tk-xsens";
  if (!fs::exists(dir)) GTEST_SKIP() << "external data folder absent: " << dir;
  ReadStats st;
  const auto t0 = std::chrono::steady_clock::now();
  const auto rec = read_recording(imu_tk((dir / "xsens_acc.mat").string(), (dir / "xsens_gyro.mat").string()), &st);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  ASSERT_EQ(rec->t_ns.size(), 51175u);
  EXPECT_EQ(rec->t_ns[0], 29'840'000);
  EXPECT_EQ(rec->acc[0], Eigen::Vector3d(33108, 33329, 36429));
  // 511.7 s at 100 Hz, raw counts in the 16-bit range.
  EXPECT_NEAR(static_cast<double>(rec->t_ns.back() - rec->t_ns.front()) * 1e-9, 511.7, 1.0);
  for (const auto& g : rec->gyr) EXPECT_TRUE((g.array() >= 0).all() && (g.array() <= 65535).all());
  const double mb =
      static_cast<double>(fs::file_size(dir / "xsens_acc.mat") + fs::file_size(dir / "xsens_gyro.mat")) / 1e6;
  std::printf("read %.1f MB of imu_tk text in %.3f s (%.0f MB/s, includes filling vectors)\n", mb, secs, mb / secs);
}

TEST(ExternalData, LpmsCu3RawDump) {
  const fs::path p = fs::path(IMURT_EXTERNAL_DATA_DIR) / "lpms-cu3-capture" / "lpmscu3Sample.dat";
  if (!fs::exists(p)) GTEST_SKIP() << "external data file absent: " << p;
  ReadOptions o = capture_options(p.string());
  lpbus::DataFormat fmt = format32(0x11BAB);
  o.data_format = fmt;
  ASSERT_EQ(lpbus::data_payload_size(fmt), 120u);
  Status status;
  ReadStats st;
  const auto v = read_all(o, status, &st);
  ASSERT_TRUE(status) << status.error().message;
  // 12,000 bytes of 131-byte frames, most damaged by lost XON/XOFF bytes: an independent scan (every 0x3A followed
  // by id, command 9, length 120, a matching LRC and CR LF) finds exactly 24 intact frames.
  EXPECT_EQ(v.size(), 24u);
  EXPECT_GT(st.frames_bad, 0u);
  for (std::size_t i = 1; i < v.size(); ++i) EXPECT_GT(v[i].t_ns, v[i - 1].t_ns);
  // A sensor at rest on a desk: |acc| about 1 g.
  for (const auto& s : v) EXPECT_NEAR(s.acc.norm(), kStandardGravity, 1.5);
}
