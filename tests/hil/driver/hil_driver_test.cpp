// Hardware-in-the-loop on a pty: `imurt sim --pty --link` as a separate process, the full driver pipeline
// (termios transport, session, raw ring, RT loop with the identity corrector, output ring) on the link.
// Checked against the simulator's --truth (every frame it produced) and --fault-log (what it injected).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "imurt/pipeline/pipeline.hpp"
#include "imurt/transport/transport.hpp"
#include "sim_process.hpp"
#include "truth_match.hpp"
#include "wire_truth.hpp"

using namespace imurt;

namespace {

using TruthRow = test::WireTruthRow;
using test::match;
using test::MatchReport;

std::vector<TruthRow> read_truth(const std::string& path) {
  return test::read_wire_truth(path);
}

std::map<std::string, std::string> read_yaml_flat(const std::string& path) {
  std::map<std::string, std::string> m;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    const auto c = line.find(':');
    if (c == std::string::npos) continue;
    std::string k = line.substr(0, c), v = line.substr(c + 1);
    while (!k.empty() && k.front() == ' ') k.erase(0, 1);
    while (!v.empty() && v.front() == ' ') v.erase(0, 1);
    if (!m.count(k)) m[k] = v;
  }
  return m;
}

// `imurt sim --pty --link` with its truth and fault logs, as a separate process (tests/support/sim_process.hpp).
struct SimProcess {
  std::string link, truth, faults;
  test::SimProcess proc;
  SimProcess(const std::string& name, const std::vector<std::string>& extra) {
    const std::string base = ::testing::TempDir() + "imurt_hil_" + name;
    link = base + ".link";
    truth = base + "_truth.csv";
    faults = base + "_faults.yaml";
    std::filesystem::remove(link);
    std::vector<std::string> args = {"--link", link, "--truth", truth, "--fault-log", faults};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_TRUE(proc.start(args)) << "no 'pty:' line from the simulator: " << proc.first_line();
  }
  bool exited(int* status) {
    if (proc.running()) return false;
    *status = proc.exit_code();
    return true;
  }
};

struct RunResult {
  std::vector<ImuSample> samples;
  pipeline::ImuPipelineStats stats;
  int sim_status = -1;
};

// Runs the pipeline on the simulator's link until the simulator exits (plus a short drain).
RunResult run_pipeline(SimProcess& sim, pipeline::ImuPipelineConfig cfg) {
  RunResult out;
  EXPECT_TRUE(std::filesystem::exists(sim.link)) << "simulator did not create " << sim.link;
  auto transport = transport::make_serial_transport(sim.link, 921600);
  cfg.session.give_up_after_ns = 0;
  pipeline::ImuPipeline p(*transport, cfg);
  const Status r = p.start();
  EXPECT_TRUE(r) << r.error().message;
  if (!r) return out;
  out.samples.reserve(10000);
  bool sim_done = false;
  Nanoseconds done_at = 0;
  ImuSample s;
  for (;;) {
    const std::uint32_t seen = p.output_bell().epoch();
    while (p.output().try_pop(s)) out.samples.push_back(s);
    if (!sim_done && sim.exited(&out.sim_status)) {
      sim_done = true;
      done_at = monotonic_now();
    }
    if (sim_done && monotonic_now() - done_at > 300'000'000) break;
    p.output_bell().wait_for(seen, std::chrono::milliseconds(20));
  }
  p.stop();
  while (p.output().try_pop(s)) out.samples.push_back(s);
  out.stats = p.stats();
  return out;
}

pipeline::ImuPipelineConfig base_config(pipeline::CorrectorThread where) {
  pipeline::ImuPipelineConfig cfg;
  cfg.corrector_thread = where;
  cfg.session.stream_rate_hz = 100;
  cfg.session.backoff_initial_ns = 20'000'000;
  cfg.session.backoff_max_ns = 200'000'000;
  cfg.rt.priority = 0;
  return cfg;
}

}  // namespace

namespace imurt::pipeline {
// Readable test names: "... GetParam() = DriverThread".
void PrintTo(CorrectorThread t, std::ostream* os) {
  *os << (t == CorrectorThread::kDriver ? "DriverThread" : "RtThread");
}
}  // namespace imurt::pipeline

namespace {

// Every driver test runs both ways: the corrector on its own RT thread (default) and on the driver thread.
class HilDriver : public ::testing::TestWithParam<pipeline::CorrectorThread> {
 protected:
  static std::string tag(const char* name) {
    return std::string(name) + (GetParam() == pipeline::CorrectorThread::kDriver ? "_1thread" : "_2threads");
  }
  static pipeline::ImuPipelineConfig config() { return base_config(GetParam()); }
};

}  // namespace

INSTANTIATE_TEST_SUITE_P(CorrectorThread, HilDriver,
                         ::testing::Values(pipeline::CorrectorThread::kRt, pipeline::CorrectorThread::kDriver),
                         [](const ::testing::TestParamInfo<pipeline::CorrectorThread>& i) {
                           return i.param == pipeline::CorrectorThread::kDriver ? std::string("DriverThread")
                                                                                : std::string("RtThread");
                         });

TEST_P(HilDriver, EverySampleArrivesOnceInOrderWithMatchingValues) {
  SimProcess sim(tag("clean"), {"--rate", "100", "--duration", "3", "--seed", "11"});
  const RunResult r = run_pipeline(sim, config());
  EXPECT_EQ(r.sim_status, 0);
  const auto truth = read_truth(sim.truth);
  ASSERT_GT(truth.size(), 250u);
  const MatchReport m = match(truth, r.samples, 3);
  EXPECT_GT(m.matched, 250u);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  EXPECT_EQ(m.not_received, 0u);
  EXPECT_EQ(r.stats.session.gaps, 0u);
  EXPECT_EQ(r.stats.session.parser.bad_checksum + r.stats.session.parser.bad_terminator, 0u);
  EXPECT_EQ(r.stats.session.ring_overflows + r.stats.output_dropped, 0u);
  EXPECT_EQ(r.stats.rt.processed, r.samples.size());  // the corrector saw every sample, on either thread
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    EXPECT_EQ(r.samples[i].sequence, r.samples[i - 1].sequence + 1);
    EXPECT_GT(r.samples[i].sensor_time_ns, r.samples[i - 1].sensor_time_ns);
    EXPECT_TRUE(r.samples[i].flags & kFlagCorrected);
  }
}

TEST_P(HilDriver, WithFaultsEveryIntactFrameArrivesAndCountersMatch) {
  SimProcess sim(tag("faults"),
                 {"--rate", "100", "--duration", "4", "--seed", "5", "--bit-error-rate", "0.001", "--garbage-every",
                  "0.3", "--drop-rate", "0.0005", "--stall", "0.4", "--stall-every", "1.5"});
  const RunResult r = run_pipeline(sim, config());
  EXPECT_EQ(r.sim_status, 0);
  const auto truth = read_truth(sim.truth);
  const auto log = read_yaml_flat(sim.faults);
  ASSERT_FALSE(log.empty()) << sim.faults;
  const MatchReport m = match(truth, r.samples, 3);
  EXPECT_GT(m.matched, 250u);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  const auto& st = r.stats.session;
  // every frame that did not arrive inside the streaming window is a counted missing sample (sensor-time gaps)
  EXPECT_EQ(st.samples_missing, m.not_received);
  EXPECT_GT(st.parser.bad_checksum + st.parser.bad_terminator + st.parser.oversize_length, 0u);
  EXPECT_GT(std::stoull(log.at("frames_corrupted")), 0u);
  // A corrupted frame can still be a valid one (LPBUS's checksum is a 16-bit sum: a flip in a data byte and one in
  // the checksum can cancel). The simulator marks those; the driver cannot but accept them.
  EXPECT_LE(m.undetectable, std::stoull(log.at("frames_undetectable")));
  // the simulator's stalls (0.4 s of silence every 1.5 s) are the driver's stalls
  EXPECT_EQ(st.stalls, std::stoull(log.at("stalls")));
  EXPECT_EQ(st.reconnects, 0u);
}

TEST_P(HilDriver, SurvivesUnplugAndReappearWithTheGapCounted) {
  // Unplugged at 1.5 s, back at 2.5 s; the next unplug would come at 4.0 s, after the end (3.8 s). With 5 s the
  // second reappearance fell on the very end of the run, and whether the driver managed to reconnect in time
  // depended on the machine's load (reconnects 1 vs reappears 2).
  SimProcess sim(tag("replug"), {"--rate", "100", "--duration", "3.8", "--seed", "3", "--disconnect-after", "1.5",
                                 "--reappear-after", "1.0"});
  const RunResult r = run_pipeline(sim, config());
  EXPECT_EQ(r.sim_status, 0);
  const auto truth = read_truth(sim.truth);
  const auto log = read_yaml_flat(sim.faults);
  const MatchReport m = match(truth, r.samples, 5);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  const auto& st = r.stats.session;
  EXPECT_GE(st.hangups, 1u);
  EXPECT_GE(st.reconnects, std::stoull(log.at("reappears")));
  EXPECT_GE(st.reconnects, 1u);
  // the device powered up again: its counter restarted (reset flagged) and the gap is estimated from host time
  EXPECT_GE(st.sensor_resets, 1u);
  EXPECT_GE(st.gaps, 1u);
  EXPECT_GE(st.samples_missing, 80u);  // ~1 s unplugged at 100 Hz plus the re-handshake
  bool reset_flag = false;
  for (const auto& s : r.samples) reset_flag |= (s.flags & kFlagSensorReset) != 0;
  EXPECT_TRUE(reset_flag);
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    EXPECT_GT(r.samples[i].sequence, r.samples[i - 1].sequence);
    EXPECT_GT(r.samples[i].sensor_time_ns, r.samples[i - 1].sensor_time_ns);
  }
}

namespace {
// The timestamp column of an `imurt stream --csv` file, after checking its EuRoC header.
std::vector<long long> csv_timestamps(const std::string& csv) {
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, pipeline::kEurocCsvHeader) << csv;
  std::vector<long long> ts;
  while (std::getline(f, line)) ts.push_back(std::stoll(line.substr(0, line.find(','))));
  return ts;
}

// Runs `imurt ARGS` (the CLI as a user runs it) and returns its exit status, stdout+stderr in out.
int run_cli(const std::vector<std::string>& args, std::string& out) {
  const test::CliResult r = test::run_cli(args, 120000, test::Stderr::kMerge);
  out += r.out;
  return r.exit_code;
}
}  // namespace

TEST(HilStreamCli, LiveAllanEstimatesAndFixedPointCorrector) {
  // 400 Hz is outside SET_STREAM_FREQ's set: the session must leave the simulator's power-up rate alone.
  SimProcess sim("cli", {"--rate", "400", "--duration", "6", "--seed", "5", "--precision", "16"});
  ASSERT_TRUE(std::filesystem::exists(sim.link));
  const std::string csv = ::testing::TempDir() + "imurt_hil_cli.csv";
  std::string out;
  const int rc = run_cli({"stream", "--port", sim.link, "--rate", "400", "--precision", "16", "--corrector", "fixed",
                          "--allan", "1", "--duration", "3", "--rt-priority", "0", "--csv", csv},
                         out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("live Allan estimate"), std::string::npos) << out;
  EXPECT_NE(out.find("final Allan estimate"), std::string::npos) << out;
  EXPECT_NE(out.find("gyr_x: N "), std::string::npos) << out;
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, pipeline::kEurocCsvHeader);
  int rows = 0;
  while (std::getline(f, line)) ++rows;
  EXPECT_GT(rows, 900);  // ~3 s at 400 Hz
  // A bad combination is refused with a clear message.
  std::string err;
  EXPECT_EQ(run_cli({"stream", "--port", sim.link, "--corrector", "fixed", "--duration", "1"}, err), 1);
  EXPECT_NE(err.find("--precision 16"), std::string::npos) << err;
}

TEST(HilStreamCli, CpuPinningStreamsAndAnUnavailableCpuIsExplained) {
  SimProcess sim("pin", {"--rate", "100", "--duration", "14", "--seed", "8"});
  ASSERT_TRUE(std::filesystem::exists(sim.link));
  // {cpu, threads}: two threads pinned, an unavailable CPU, and the corrector on the (pinned) driver thread.
  const std::pair<std::string, std::string> runs[] = {{"0", "2"}, {"4095", "2"}, {"0", "1"}, {"4095", "1"}};
  for (const auto& [cpu, threads] : runs) {
    const std::string csv = ::testing::TempDir() + "imurt_hil_pin_" + cpu + "_" + threads + ".csv";
    std::string out;
    const int rc = run_cli({"stream", "--port", sim.link, "--rate", "100", "--cpu", cpu, "--threads", threads,
                            "--duration", "1.5", "--rt-priority", "0", "--csv", csv},
                           out);
    ASSERT_EQ(rc, 0) << out;
    EXPECT_GT(csv_timestamps(csv).size(), 100u) << "cpu " << cpu << ", threads " << threads;  // ~1.5 s at 100 Hz
    const bool warned = out.find("CPU 4095") != std::string::npos;
    EXPECT_EQ(warned, cpu == "4095") << out;  // CPU 0 exists everywhere; 4095 is refused, explained
  }
  std::string err;
  EXPECT_NE(run_cli({"stream", "--port", sim.link, "--threads", "3", "--duration", "1"}, err), 0);
  EXPECT_NE(err.find("--threads"), std::string::npos) << err;
}

// The low-CPU configuration from the CLI: corrector on the driver thread, periodic reads every 10 ms at 400 Hz.
// Every row comes once, in order (strictly increasing timestamps about 2.5 ms apart); a bad period is refused.
TEST(HilStreamCli, OneThreadWithPeriodicReadsStreamsEverySample) {
  SimProcess sim("periodic", {"--rate", "400", "--duration", "8", "--seed", "9"});
  ASSERT_TRUE(std::filesystem::exists(sim.link));
  const std::string csv = ::testing::TempDir() + "imurt_hil_periodic.csv";
  std::string out;
  const int rc = run_cli({"stream", "--port", sim.link, "--rate", "400", "--threads", "1", "--read-period", "10",
                          "--duration", "2", "--rt-priority", "0", "--csv", csv},
                         out);
  ASSERT_EQ(rc, 0) << out;
  const std::vector<long long> ts = csv_timestamps(csv);
  EXPECT_GT(ts.size(), 600u) << out;  // ~2 s at 400 Hz
  // The sensor clock counts 2 ms: at 400 Hz consecutive samples are 2 or 4 ms apart in sensor time, 2.5 ms on
  // average. A lost sample would show as a step of 6 ms or more, a doubled one as a step <= 0. The first 50 rows
  // are left out: until the clock mapping has its first minimum the start-up burst is spread over a few ns
  // (docs/driver.md, "Clock mapping").
  std::size_t odd_steps = 0;
  for (std::size_t i = 50; i < ts.size(); ++i) {
    const long long step = ts[i] - ts[i - 1];
    if (step < 1'500'000 || step > 4'500'000) ++odd_steps;
  }
  EXPECT_EQ(odd_steps, 0u);
  ASSERT_GT(ts.size(), 1u);
  EXPECT_NEAR(static_cast<double>(ts.back() - ts.front()) / static_cast<double>(ts.size() - 1), 2.5e6, 0.05e6);
  std::string err;
  EXPECT_NE(run_cli({"stream", "--port", sim.link, "--read-period", "500", "--duration", "1"}, err), 0);
  EXPECT_NE(err.find("--read-period"), std::string::npos) << err;
}
