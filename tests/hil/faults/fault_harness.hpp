// The fault matrix's harness (docs/reliability.md, "Fault matrix"): `imurt sim --pty --link` with a fault
// configuration as a child process, the ImuPipeline (termios transport, session, raw ring, RT loop, output ring) on
// its link in this process, and what the simulator says it did (truth file, fault log) read back.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "imurt/pipeline/pipeline.hpp"
#include "imurt/transport/transport.hpp"
#include "sim_process.hpp"
#include "truth_match.hpp"
#include "wire_truth.hpp"

namespace imurt::faults_test {

/// The fault log (`--fault-log`): flat `key: value` lines; lists as `key: [a, b]`.
struct FaultLog {
  std::map<std::string, std::string> kv;
  [[nodiscard]] std::uint64_t u(const std::string& key) const {
    const auto it = kv.find(key);
    EXPECT_NE(it, kv.end()) << "fault log has no " << key;
    return it == kv.end() ? 0 : std::stoull(it->second);
  }
  [[nodiscard]] std::vector<std::int64_t> times(const std::string& key) const {
    std::vector<std::int64_t> v;
    const auto it = kv.find(key);
    EXPECT_NE(it, kv.end()) << "fault log has no " << key;
    if (it == kv.end()) return v;
    std::string s = it->second;
    for (char& c : s)
      if (c == '[' || c == ']' || c == ',') c = ' ';
    std::istringstream in(s);
    long long x = 0;
    while (in >> x) v.push_back(x);
    return v;
  }
};

inline FaultLog read_fault_log(const std::string& path) {
  FaultLog log;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line[0] == ' ') continue;  // comments, the config's nested keys
    const auto c = line.find(':');
    if (c == std::string::npos) continue;
    std::string v = line.substr(c + 1);
    while (!v.empty() && v.front() == ' ') v.erase(0, 1);
    log.kv[line.substr(0, c)] = v;
  }
  return log;
}

/// `imurt sim --pty --link L --truth T --fault-log F --config C ARGS` (C holds `yaml`, the faults and the device).
struct Sim {
  std::string link, truth, faults, config;
  test::SimProcess proc;
  Sim(const std::string& name, const std::vector<std::string>& args, const std::string& yaml = {}) {
    // the process id in every path: two runs at once (the soak beside a test pass) must not share a link or a file
    const std::string base = ::testing::TempDir() + "imurt_faults_" + name + "_" + std::to_string(::getpid());
    link = base + ".link";
    truth = base + "_truth.csv";
    faults = base + "_faults.yaml";
    config = base + "_sim.yaml";
    std::filesystem::remove(link);
    std::vector<std::string> argv = {"--link", link, "--truth", truth, "--fault-log", faults};
    if (!yaml.empty()) {
      std::ofstream(config) << yaml;
      argv.insert(argv.end(), {"--config", config});
    }
    argv.insert(argv.end(), args.begin(), args.end());
    EXPECT_TRUE(proc.start(argv)) << "no 'pty:' line from the simulator: " << proc.first_line();
  }
  [[nodiscard]] FaultLog log() const { return read_fault_log(faults); }
  [[nodiscard]] std::vector<test::WireTruthRow> truth_rows() const { return test::read_wire_truth(truth); }
};

struct PipelineRun {
  std::vector<ImuSample> samples;
  pipeline::ImuPipelineStats stats;
  int sim_status = -1;
  bool started = false;
  std::string start_error;
  bool driver_ended_early = false;  // the driver thread ended before stop(): a thread death
  std::string driver_error;
  std::vector<std::int64_t> streaming_mono_ns;  // CLOCK_MONOTONIC of each start of streaming (connect, reconfigure)
};

/// Consumer hook, called between pops with the seconds since start: false = do not pop this round (a consumer that
/// stops reading).
using ConsumerHook = std::function<bool(double elapsed_s)>;

inline pipeline::ImuPipelineConfig matrix_config(std::uint32_t rate_hz = 500) {
  pipeline::ImuPipelineConfig cfg;
  cfg.corrector_thread = pipeline::CorrectorThread::kRt;
  cfg.session.stream_rate_hz = rate_hz;
  cfg.session.give_up_after_ns = 0;
  cfg.rt.priority = 0;
  cfg.rt.realtime.lock_memory = false;
  return cfg;
}

/// The pipeline on the simulator's link until the simulator exits (plus a 300 ms drain).
inline PipelineRun run_pipeline(Sim& sim, const pipeline::ImuPipelineConfig& cfg, const ConsumerHook& hook = {},
                                std::size_t reserve = 1 << 15) {
  PipelineRun out;
  auto transport = transport::make_serial_transport(sim.link, 921600);
  pipeline::ImuPipeline p(*transport, cfg);
  out.streaming_mono_ns.reserve(4096);  // filled on the driver thread, read after stop() (joined)
  p.session().on_streaming = [&out](const DeviceIdentity&, const lpbus::DataFormat&) {
    if (out.streaming_mono_ns.size() < out.streaming_mono_ns.capacity())
      out.streaming_mono_ns.push_back(monotonic_now());
  };
  const Status r = p.start();
  out.started = static_cast<bool>(r);
  if (!r) {
    out.start_error = r.error().message;
    out.stats = p.stats();
    out.sim_status = sim.proc.stop(SIGTERM, 10000);
    return out;
  }
  out.samples.reserve(reserve);
  const Nanoseconds t0 = monotonic_now();
  bool sim_done = false;
  Nanoseconds done_at = 0;
  ImuSample s;
  for (;;) {
    const std::uint32_t seen = p.output_bell().epoch();
    const double elapsed = static_cast<double>(monotonic_now() - t0) * 1e-9;
    if (!hook || hook(elapsed))
      while (p.output().try_pop(s)) out.samples.push_back(s);
    if (p.finished()) out.driver_ended_early = true;
    if (!sim_done && !sim.proc.running()) {
      sim_done = true;
      out.sim_status = sim.proc.exit_code();
      done_at = monotonic_now();
    }
    if (sim_done && monotonic_now() - done_at > 300'000'000) break;
    p.output_bell().wait_for(seen, std::chrono::milliseconds(20));
  }
  if (p.finished()) out.driver_ended_early = true;
  out.driver_error = p.error();
  p.stop();
  while (p.output().try_pop(s)) out.samples.push_back(s);
  out.stats = p.stats();
  return out;
}

/// What every row asserts: no thread death, mapped time and sequence strictly increasing, the RT loop kept up
/// (every sample the session produced was staged; the raw ring never overflowed).
inline void expect_common(const PipelineRun& r) {
  EXPECT_TRUE(r.started) << r.start_error;
  EXPECT_FALSE(r.driver_ended_early) << "driver thread ended: " << r.driver_error;
  EXPECT_EQ(r.sim_status, 0);
  std::size_t backwards = 0, seq_bad = 0;
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    if (r.samples[i].sensor_time_ns <= r.samples[i - 1].sensor_time_ns) ++backwards;
    if (static_cast<std::int32_t>(r.samples[i].sequence - r.samples[i - 1].sequence) <= 0) ++seq_bad;
  }
  EXPECT_EQ(backwards, 0u) << "mapped time went backwards or stood still";
  EXPECT_EQ(seq_bad, 0u);
  const auto& st = r.stats.session;
  std::printf(
      "[counters] samples %llu, gaps %llu, missing %llu, sensor_resets %llu, stalls %llu, reconnects %llu, "
      "hangups %llu, io_errors %llu, open_failures %llu, restarts %llu, foreign_devices %llu, decode_errors "
      "%llu, delivered %zu\n",
      static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.gaps),
      static_cast<unsigned long long>(st.samples_missing), static_cast<unsigned long long>(st.sensor_resets),
      static_cast<unsigned long long>(st.stalls), static_cast<unsigned long long>(st.reconnects),
      static_cast<unsigned long long>(st.hangups), static_cast<unsigned long long>(st.io_errors),
      static_cast<unsigned long long>(st.open_failures), static_cast<unsigned long long>(st.restarts),
      static_cast<unsigned long long>(st.foreign_devices), static_cast<unsigned long long>(st.decode_errors),
      r.samples.size());
  EXPECT_EQ(st.ring_overflows, 0u) << "the RT loop fell behind (raw ring full)";
  EXPECT_EQ(r.stats.rt.processed, st.samples) << "samples the RT loop did not stage";
}

/// The holes in the sequence at the sensor resets (each power cycle): the samples the host clock says went by while
/// the counter said nothing. The driver's samples_missing = the frames lost within power cycles + these.
inline std::uint64_t reset_holes(const std::vector<ImuSample>& samples) {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < samples.size(); ++i)
    if ((samples[i].flags & kFlagSensorReset) != 0) n += samples[i].sequence - samples[i - 1].sequence - 1;
  return n;
}

/// Frames at the end of a power cycle the pty may drop when the simulator closes it (a hang-up flushes the input
/// the driver had not read yet): 50 ms at 500 Hz, for a driver thread that a loaded host left waiting.
inline constexpr std::size_t kHangupTailFrames = 25;

/// Per reappearance (monotonic ns): ms from it to the first delivered sample received after it; -1 when none came.
inline std::vector<double> recovery_ms(const std::vector<ImuSample>& samples, const std::vector<std::int64_t>& at) {
  std::vector<double> out;
  for (const std::int64_t t : at) {
    double gap = -1;
    for (const ImuSample& s : samples)
      if (s.host_time_ns > t) {
        gap = static_cast<double>(s.host_time_ns - t) * 1e-6;
        break;
      }
    out.push_back(gap);
  }
  return out;
}

/// Per sensor reboot (monotonic ns): ms from it to the first sample received after the session streamed again
/// (reconfigured: the first on_streaming after the reboot). -1 when it did not.
inline std::vector<double> reconfigure_ms(const std::vector<ImuSample>& samples,
                                          const std::vector<std::int64_t>& streaming,
                                          const std::vector<std::int64_t>& at) {
  std::vector<double> out;
  for (const std::int64_t t : at) {
    const auto s = std::upper_bound(streaming.begin(), streaming.end(), t);
    double ms = -1;
    if (s != streaming.end()) {
      const std::vector<std::int64_t> again{*s};
      ms = recovery_ms(samples, again).front();
      if (ms >= 0) ms += static_cast<double>(*s - t) * 1e-6;
    }
    out.push_back(ms);
  }
  return out;
}

/// "n 100, median 31.2 ms, p95 .., max .." for the test log (docs/reliability.md takes the figures from it).
inline std::string summary_ms(std::vector<double> v) {
  if (v.empty()) return "n 0";
  std::sort(v.begin(), v.end());
  char b[160];
  std::snprintf(b, sizeof b, "n %zu, min %.1f ms, median %.1f ms, p95 %.1f ms, max %.1f ms", v.size(), v.front(),
                v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 95 / 100)], v.back());
  return b;
}

}  // namespace imurt::faults_test
