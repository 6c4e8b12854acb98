// Soak (docs/reliability.md, "Soak"): IMURT_SOAK_SECONDS at 500 Hz on the simulator's pty with faults on all the
// time (bit errors, garbage bursts, stalls, an unplug every 30 s, a sensor clock 40 ppm fast), the ImuPipeline in
// this process. Asserts: the process's RSS flat once warmed up, every intact frame delivered and every loss counted,
// the driver's counters equal to the simulator's fault log, the mapped clock following the drifting sensor clock
// (no drift of host receipt - mapped time over the run), no thread death, the RT loop staging every sample.
// The samples go to a file as they come (fixed memory), and are matched against the truth file at the end.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "fault_harness.hpp"

#if !defined(IMURT_SOAK_SECONDS) || !defined(IMURT_SOAK_SUITE)
#error "IMURT_SOAK_SECONDS (the soak's length) and IMURT_SOAK_SUITE (its test suite's name: one per binary)"
#endif

using namespace imurt;

namespace {

std::int64_t rss_bytes(pid_t pid) {
  const std::string path = pid == 0 ? "/proc/self/statm" : "/proc/" + std::to_string(pid) + "/statm";
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return -1;
  long long size = 0, resident = 0;
  const int n = std::fscanf(f, "%lld %lld", &size, &resident);
  std::fclose(f);
  return n == 2 ? resident * ::sysconf(_SC_PAGESIZE) : -1;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

TEST(IMURT_SOAK_SUITE, At500HzWithFaults) {
  constexpr double kSeconds = IMURT_SOAK_SECONDS;
  constexpr double kConnected = 29.5, kOutage = 0.5, kStallEvery = 7.3, kStall = 0.3;
  char dur[32];
  std::snprintf(dur, sizeof dur, "%.1f", kSeconds);
  const std::string yaml =
      "faults:\n  bit_error_rate: 0.0001\n  garbage_every_s: 2\n  stall_s: 0.3\n  stall_every_s: "
      "7.3\n  disconnect_after_s: 29.5\n  reappear_after_s: 0.5\n  clock_drift_ppm: 40\n";
  faults_test::Sim sim("soak", {"--rate", "500", "--duration", dur, "--seed", "41"}, yaml);
  auto cfg = faults_test::matrix_config();
  auto transport = transport::make_serial_transport(sim.link, 921600);
  pipeline::ImuPipeline p(*transport, cfg);
  const Status started = p.start();
  ASSERT_TRUE(started) << started.error().message;

  const std::string samples_path =
      ::testing::TempDir() + "imurt_faults_soak_samples_" + std::to_string(::getpid()) + ".bin";
  std::FILE* out = std::fopen(samples_path.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  std::vector<std::pair<double, std::int64_t>> rss;  // (s, bytes), one every 5 s: reserved, no growth
  rss.reserve(static_cast<std::size_t>(kSeconds / 5) + 16);
  std::vector<std::int64_t> sim_rss;
  sim_rss.reserve(rss.capacity());
  const Nanoseconds t0 = monotonic_now();
  double next_rss = 5;
  bool sim_done = false, ended_early = false;
  int sim_status = -1;
  Nanoseconds done_at = 0;
  std::uint64_t n = 0;
  ImuSample s;
  for (;;) {
    const std::uint32_t seen = p.output_bell().epoch();
    while (p.output().try_pop(s)) {
      std::fwrite(&s, sizeof s, 1, out);
      ++n;
    }
    const double t = static_cast<double>(monotonic_now() - t0) * 1e-9;
    if (t >= next_rss) {
      rss.emplace_back(t, rss_bytes(0));
      if (const std::int64_t b = rss_bytes(sim.proc.pid()); b > 0) sim_rss.push_back(b);  // none once it exited
      next_rss += 5;
    }
    if (p.finished()) ended_early = true;
    if (!sim_done && !sim.proc.running()) {
      sim_done = true;
      sim_status = sim.proc.exit_code();
      done_at = monotonic_now();
    }
    if (sim_done && monotonic_now() - done_at > 300'000'000) break;
    p.output_bell().wait_for(seen, std::chrono::milliseconds(20));
  }
  const std::string driver_error = p.error();
  p.stop();
  while (p.output().try_pop(s)) std::fwrite(&s, sizeof s, 1, out);
  ASSERT_EQ(std::fclose(out), 0);

  faults_test::PipelineRun r;
  r.started = true;
  r.sim_status = sim_status;
  r.driver_ended_early = ended_early;
  r.driver_error = driver_error;
  r.stats = p.stats();
  {
    std::FILE* in = std::fopen(samples_path.c_str(), "rb");
    ASSERT_NE(in, nullptr);
    r.samples.reserve(n + 16);
    while (std::fread(&s, sizeof s, 1, in) == 1) r.samples.push_back(s);
    std::fclose(in);
    std::remove(samples_path.c_str());
  }
  faults_test::expect_common(r);

  // RSS flat: after the first quarter (warm-up: rings touched, stdio buffers, the first reconnect), it grows by
  // less than 512 KiB to the end.
  ASSERT_GE(rss.size(), 4u);
  const std::size_t warm = rss.size() / 4;
  std::int64_t peak = 0;
  for (std::size_t i = warm; i < rss.size(); ++i) peak = std::max(peak, rss[i].second);
  EXPECT_LT(peak - rss[warm].second, 512 * 1024) << "RSS grew from " << rss[warm].second << " to " << peak;

  // Every intact frame delivered, every loss counted.
  const auto truth = sim.truth_rows();
  const auto log = sim.log();
  const test::MatchReport m = test::match(truth, r.samples, faults_test::kHangupTailFrames);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  EXPECT_LE(m.undetectable, log.u("frames_undetectable"));
  const auto& st = r.stats.session;
  EXPECT_EQ(st.samples_missing, m.not_received + faults_test::reset_holes(r.samples));
  // Counters against the fault log.
  const std::uint64_t reappears = log.u("reappears");
  EXPECT_EQ(reappears, static_cast<std::uint64_t>(kSeconds / (kConnected + kOutage)));
  EXPECT_EQ(st.reconnects, reappears);
  EXPECT_GE(st.hangups + st.io_errors, log.u("disconnects"));
  EXPECT_EQ(st.restarts, 0u);
  // A stall that starts within a second of an unplug or reappearance is seen as part of the outage (or not at all):
  // those are left out of the comparison.
  std::uint64_t near_outage = 0;
  for (double ts = kStallEvery; ts < kSeconds; ts += kStallEvery) {
    const double phase = std::fmod(ts, kConnected + kOutage);
    if (phase > kConnected - 1.0 - kStall || phase < 1.0) ++near_outage;
  }
  const auto stalls = static_cast<std::int64_t>(log.u("stalls"));
  EXPECT_LE(std::llabs(static_cast<std::int64_t>(st.stalls) - stalls), static_cast<long long>(near_outage))
      << "driver stalls " << st.stalls << ", simulator " << stalls;
  EXPECT_GT(log.u("frames_corrupted"), 0u);
  EXPECT_GT(log.u("garbage_bursts"), 0u);

  // The mapped clock follows the sensor clock (40 ppm fast): over a window of 10 % of the run (after the first 10 %,
  // and near the end), within one power cycle, the mapped time advances per sensor count by 2 ms / (1 + 40e-6): a
  // rate of -40 ppm against the nominal 2 ms, fitted by least squares (a mapping that kept the nominal rate, or
  // drifted, would be 40 ppm off). The receipt - mapped medians are printed (they move with the host's load).
  struct Window {
    double ppm = NAN, median_ms = NAN;
    std::size_t n = 0;
  };
  auto window = [&](double from, double to) {
    const Nanoseconds a = t0 + static_cast<Nanoseconds>(from * kSeconds * 1e9);
    const Nanoseconds b = t0 + static_cast<Nanoseconds>(to * kSeconds * 1e9);
    std::size_t first = 0, last = 0;  // [first, last): the window's samples of its last power cycle
    for (std::size_t i = 0; i < r.samples.size(); ++i) {
      const ImuSample& x = r.samples[i];
      if (x.host_time_ns < a) continue;
      if (x.host_time_ns >= b) break;
      if (last == 0 || (x.flags & kFlagSensorReset) != 0) first = i;
      last = i + 1;
    }
    Window w;
    w.n = last - first;
    if (w.n < 100) return w;
    double mx = 0, my = 0;
    std::vector<double> d;
    d.reserve(w.n);
    for (std::size_t i = first; i < last; ++i) {
      mx += static_cast<double>(r.samples[i].sensor_ticks - r.samples[first].sensor_ticks);
      my += static_cast<double>(r.samples[i].sensor_time_ns - r.samples[first].sensor_time_ns);
      d.push_back(static_cast<double>(r.samples[i].host_time_ns - r.samples[i].sensor_time_ns) * 1e-6);
    }
    mx /= static_cast<double>(w.n);
    my /= static_cast<double>(w.n);
    double sxy = 0, sxx = 0;
    for (std::size_t i = first; i < last; ++i) {
      const double x = static_cast<double>(r.samples[i].sensor_ticks - r.samples[first].sensor_ticks) - mx;
      const double y = static_cast<double>(r.samples[i].sensor_time_ns - r.samples[first].sensor_time_ns) - my;
      sxy += x * y;
      sxx += x * x;
    }
    w.ppm = (sxy / sxx / 2e6 - 1.0) * 1e6;
    w.median_ms = quantile(std::move(d), 0.5);
    return w;
  };
  const Window early = window(0.1, 0.2), late = window(0.85, 0.95);
  const double expected_ppm = (1.0 / (1.0 + 40e-6) - 1.0) * 1e6;
  EXPECT_NEAR(early.ppm, expected_ppm, 10.0) << "mapped rate after 10 %, over " << early.n << " samples";
  EXPECT_NEAR(late.ppm, expected_ppm, 10.0) << "mapped rate near the end, over " << late.n << " samples";

  std::printf(
      "[figures] soak %.0f s at 500 Hz: samples %llu, RSS %.2f MB at %.0f s -> peak %.2f MB (+%lld KiB); "
      "sim RSS %.2f -> %.2f MB; frames %llu, corrupted %llu, missing %llu, stalls %llu (sim %lld), "
      "reconnects %llu; mapped rate %+.1f ppm early, %+.1f ppm late (sensor: %+.1f); receipt - mapped median %.3f ms "
      "early, %.3f ms late\n",
      kSeconds, static_cast<unsigned long long>(st.samples), static_cast<double>(rss[warm].second) / 1e6,
      rss[warm].first, static_cast<double>(peak) / 1e6, static_cast<long long>((peak - rss[warm].second) / 1024),
      static_cast<double>(sim_rss.size() > warm ? sim_rss[warm] : 0) / 1e6,
      static_cast<double>(sim_rss.empty() ? 0 : sim_rss.back()) / 1e6,
      static_cast<unsigned long long>(log.u("frames_total")),
      static_cast<unsigned long long>(log.u("frames_corrupted")), static_cast<unsigned long long>(st.samples_missing),
      static_cast<unsigned long long>(st.stalls), static_cast<long long>(stalls),
      static_cast<unsigned long long>(st.reconnects), early.ppm, late.ppm, expected_ppm, early.median_ms,
      late.median_ms);
}
