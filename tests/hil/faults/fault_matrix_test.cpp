// The fault matrix on the simulator's pty (docs/reliability.md, "Fault matrix"): one test per fault, each checked
// against what the simulator says it did. Every row asserts (fault_harness.hpp, expect_common): no thread death,
// mapped time and sequence strictly increasing, the RT loop staged every sample (raw ring never full); and, per
// fault, that every intact frame arrived and the driver's counters equal the injected faults where they correspond.
// Recovery times (the device back -> the first sample delivered) are printed as "[figures]" lines (the docs' figures)
// and bounded by the 1 s, which holds with a wide margin on this loaded VM (measured: tens of ms).
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "fault_harness.hpp"

using namespace imurt;
using faults_test::expect_common;
using faults_test::PipelineRun;
using faults_test::recovery_ms;
using faults_test::Sim;
using faults_test::summary_ms;
using test::match;
using test::MatchReport;

namespace {

constexpr double kRecoveryBoundMs = 1000;  // the bound; the measured figures are far below (test log)

// Every received sample an intact (or undetectably damaged) frame, in order, with its values; every intact frame
// after the first received one of its power cycle received; every frame that did not arrive a counted missing one.
void expect_intact_delivered(const PipelineRun& r, const Sim& sim, std::size_t tail_slack = 3) {
  const auto truth = sim.truth_rows();
  ASSERT_GT(truth.size(), 100u);
  const MatchReport m = match(truth, r.samples, tail_slack);
  EXPECT_GT(m.matched, 100u);
  // A corrupted frame the checksum cannot tell (frames_undetectable) is delivered with its damage: when the damage
  // is in the timestamp it matches no truth row (unknown), and its bogus time makes gaps that were not there.
  const std::uint64_t undetectable = sim.log().u("frames_undetectable");
  EXPECT_LE(m.unknown + m.undetectable, undetectable);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  // The driver's missing samples: the frames lost within a power cycle, plus across each power cycle (a sensor reset:
  // the counter says nothing) the samples the host clock says went by, the hole left in the sequence.
  const std::uint64_t lost = m.not_received + faults_test::reset_holes(r.samples);
  if (undetectable == 0) {
    EXPECT_EQ(r.stats.session.samples_missing, lost);
  } else {
    std::printf("[figures] %llu undetectable frames: driver missing %llu, frames not received + reset holes %llu\n",
                static_cast<unsigned long long>(undetectable),
                static_cast<unsigned long long>(r.stats.session.samples_missing),
                static_cast<unsigned long long>(lost));
  }
}

}  // namespace

// ---- line errors ----------------------------------------------------------------------------------------------

class BitErrors : public ::testing::TestWithParam<double> {};
namespace {
std::string ber_name(const ::testing::TestParamInfo<double>& i) {
  return "BER_1e_" + std::to_string(static_cast<int>(std::lround(-std::log10(i.param))));
}
}  // namespace
INSTANTIATE_TEST_SUITE_P(Rate, BitErrors, ::testing::Values(1e-5, 1e-4, 1e-3, 1e-2), ber_name);

TEST_P(BitErrors, EveryIntactFrameDeliveredAndEveryLossCounted) {
  char ber[32];
  std::snprintf(ber, sizeof ber, "%g", GetParam());
  Sim sim(std::string("ber_") + std::to_string(std::lround(-std::log10(GetParam()))),
          {"--rate", "500", "--duration", "5", "--seed", "21", "--bit-error-rate", ber});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  expect_intact_delivered(r, sim);
  const auto log = sim.log();
  const auto& st = r.stats.session;
  // every corrupted frame the checksum can see is refused by the parser: at least one bad candidate per such frame
  // that reached the driver (frames corrupted before the handshake never did: <= on the driver's side)
  const std::uint64_t bad = st.parser.bad_checksum + st.parser.bad_terminator + st.parser.oversize_length;
  EXPECT_LE(bad, log.u("frames_corrupted") + log.u("replies_corrupted") + 4 * log.u("bit_errors"));
  if (log.u("frames_corrupted") > 20) {
    EXPECT_GT(bad, 0u);
  }
  EXPECT_EQ(st.reconnects, 0u);
  EXPECT_EQ(st.restarts, 0u);
  EXPECT_EQ(st.stalls, 0u);
  std::printf(
      "[figures] BER %s: frames %llu, corrupted %llu, undetectable %llu; driver: samples %llu, missing %llu, "
      "bad candidates %llu, bytes skipped %llu\n",
      ber, static_cast<unsigned long long>(log.u("frames_total")),
      static_cast<unsigned long long>(log.u("frames_corrupted")),
      static_cast<unsigned long long>(log.u("frames_undetectable")), static_cast<unsigned long long>(st.samples),
      static_cast<unsigned long long>(st.samples_missing), static_cast<unsigned long long>(bad),
      static_cast<unsigned long long>(st.parser.bytes_skipped));
}

TEST(FaultMatrix, GarbageBurstsAndDroppedBytes) {
  Sim sim("bursts",
          {"--rate", "500", "--duration", "5", "--seed", "22", "--garbage-every", "0.05", "--drop-rate", "0.0005"});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  expect_intact_delivered(r, sim);
  const auto log = sim.log();
  EXPECT_GT(log.u("garbage_bursts"), 80u);
  EXPECT_GT(log.u("bytes_dropped_random"), 0u);
  // the garbage is skipped, never a frame: bytes skipped at least the garbage that came after the handshake
  EXPECT_GT(r.stats.session.parser.bytes_skipped, log.u("garbage_bytes") / 2);
  EXPECT_EQ(r.stats.session.reconnects, 0u);
  EXPECT_EQ(r.stats.session.restarts, 0u);
}

TEST(FaultMatrix, LostFlowControlBytes) {
  // XON/XOFF eats 0x11 and 0x13: every frame holding one is damaged (the payload's floats hold them often).
  Sim sim("xonxoff", {"--rate", "500", "--duration", "4", "--seed", "23", "--drop-xonxoff"});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  expect_intact_delivered(r, sim);
  const auto log = sim.log();
  EXPECT_GT(log.u("bytes_dropped_xonxoff"), 0u);
  EXPECT_GT(log.u("frames_corrupted"), 0u);
  EXPECT_EQ(r.stats.session.reconnects, 0u);
}

TEST(FaultMatrix, StallsAreCountedAndStreamingResumes) {
  Sim sim("stalls", {"--rate", "500", "--duration", "5.0", "--seed", "24", "--stall", "0.4", "--stall-every", "1.3"});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  expect_intact_delivered(r, sim);
  const auto log = sim.log();
  const auto& st = r.stats.session;
  EXPECT_EQ(log.u("stalls"), 3u);         // at 1.3, 2.6, 3.9 s
  EXPECT_EQ(st.stalls, log.u("stalls"));  // 0.4 s of silence > the 250 ms stall timeout, each counted once
  EXPECT_EQ(st.gaps, log.u("stalls"));    // one timestamp gap each
  EXPECT_EQ(st.reconnects, 0u);           // 0.4 s < reconnect_after (2 s): no reconnect
}

// ---- the device goes away and comes back -----------------------------------------------------------------------

TEST(FaultMatrix, UnplugReplugHundredTimesRecoversWithinOneSecondEachTime) {
  // Connected 0.3 s, unplugged 0.15 s, 100 times (the 100th reappearance at 45.0 s, the next unplug after the end).
  Sim sim("replug100", {"--rate", "500", "--duration", "45.25", "--seed", "25", "--disconnect-after", "0.3",
                        "--reappear-after", "0.15"});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config(), {}, 1 << 16);
  expect_common(r);
  expect_intact_delivered(r, sim, faults_test::kHangupTailFrames);
  const auto log = sim.log();
  const auto& st = r.stats.session;
  // (each event falls on the first 2 ms sample deadline at or after its time: 100 of each, give or take the last)
  EXPECT_GE(log.u("reappears"), 100u);
  EXPECT_LE(log.u("disconnects"), log.u("reappears") + 1);
  EXPECT_EQ(st.reconnects, log.u("reappears"));  // each reappearance: one re-handshake
  EXPECT_GE(st.hangups + st.io_errors, log.u("disconnects"));
  EXPECT_EQ(st.sensor_resets, log.u("reappears"));  // each power-up restarts the counter: flagged
  EXPECT_EQ(st.gaps, log.u("reappears"));           // and leaves one gap
  EXPECT_EQ(st.restarts, 0u);                       // a reconnect's own reset is no restart
  const std::vector<double> rec = recovery_ms(r.samples, log.times("reappear_mono_ns"));
  ASSERT_EQ(rec.size(), log.u("reappears"));
  for (std::size_t i = 0; i < rec.size(); ++i) {
    EXPECT_GE(rec[i], 0) << "no sample after reappearance " << i;
    EXPECT_LE(rec[i], kRecoveryBoundMs) << "reappearance " << i;
  }
  std::printf("[figures] replug x100: recovery (reappearance -> first sample) %s; open failures %llu\n",
              summary_ms(rec).c_str(), static_cast<unsigned long long>(st.open_failures));
}

TEST(FaultMatrix, TwoSecondOutageRecoversWithinOneSecond) {
  // The case: a 2 s outage used to cost a 3.2 s gap (backoff doubling to 1.6 s).
  Sim sim("outage2s", {"--rate", "500", "--duration", "4.5", "--seed", "26", "--disconnect-after", "1.0",
                       "--reappear-after", "2.0"});
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  expect_intact_delivered(r, sim, faults_test::kHangupTailFrames);
  const auto log = sim.log();
  ASSERT_EQ(log.u("reappears"), 1u);
  EXPECT_EQ(r.stats.session.reconnects, 1u);
  const std::vector<double> rec = recovery_ms(r.samples, log.times("reappear_mono_ns"));
  ASSERT_EQ(rec.size(), 1u);
  EXPECT_GE(rec[0], 0);
  EXPECT_LE(rec[0], kRecoveryBoundMs);
  std::printf("[figures] 2 s outage: recovery %s\n", summary_ms(rec).c_str());
}

class SensorReboot : public ::testing::TestWithParam<bool> {};
INSTANTIATE_TEST_SUITE_P(PowerUpFormat, SensorReboot, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "SameAsConfigured" : "Different");
                         });

// The sensor reboots with the link open (a brown-out, a watchdog): its counter restarts at 0 and it streams its
// power-up settings. The session notices (counter reset, or frames that stop fitting the format), configures it
// again without reopening the port, and the mapped time goes on forward.
TEST_P(SensorReboot, DetectedReconfiguredAndMappedTimeGoesOn) {
  const bool same = GetParam();
  // Same: the device powers up in exactly what the driver configures (0x1080D, 32-bit, radians, 500 Hz): only the
  // counter reset shows the reboot. Different: it powers up in degrees and 16-bit: its frames do not fit.
  const std::string yaml = std::string("device:\n  radians: ") + (same ? "true" : "false") +
                           "\n  precision: " + (same ? "32" : "16") + "\nfaults:\n  reboot_every_s: 1.5\n";
  Sim sim(same ? "reboot_same" : "reboot_diff", {"--rate", "500", "--duration", "6.8", "--seed", "27"}, yaml);
  auto cfg = faults_test::matrix_config();
  cfg.session.format.mask = 0x1080D;
  const PipelineRun r = run_pipeline(sim, cfg);
  expect_common(r);
  const auto log = sim.log();
  const auto& st = r.stats.session;
  ASSERT_EQ(log.u("reboots"), 4u);
  EXPECT_EQ(st.restarts, log.u("reboots"));
  EXPECT_EQ(st.reconnects, 0u);  // the port stayed open
  EXPECT_LE(st.hangups, 1u);     // the simulator's exit at the end
  if (same) {
    EXPECT_EQ(st.sensor_resets, log.u("reboots"));
  } else {
    EXPECT_GE(st.decode_errors, log.u("reboots"));  // the frames that showed it
  }
  const auto truth = sim.truth_rows();
  // A frame the device sent between the reboot and the session's GOTO_COMMAND_MODE is skipped by the handshake:
  // at most 25 per reboot (50 ms at 500 Hz; measured: see the figures line).
  const MatchReport m = match(truth, r.samples, 3);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  EXPECT_LE(m.intact_missed, 25 * log.u("reboots"));
  const std::vector<double> rec =
      faults_test::reconfigure_ms(r.samples, r.streaming_mono_ns, log.times("reboot_mono_ns"));
  ASSERT_EQ(rec.size(), 4u);
  for (const double ms : rec) {
    EXPECT_GE(ms, 0);
    EXPECT_LE(ms, kRecoveryBoundMs);
  }
  std::printf(
      "[figures] reboot (%s power-up format): restarts %llu, intact frames skipped %zu, streaming again "
      "after the reboot %s\n",
      same ? "same" : "different", static_cast<unsigned long long>(st.restarts), m.intact_missed,
      summary_ms(rec).c_str());
}

TEST(FaultMatrix, AnotherDeviceAnsweringAfterAReplugIsNotStreamed) {
  // Unplugged at 1 s; 0.3 s later another unit (serial SIM0000099) answers on the port until the end (2.2 s: the
  // next unplug would be at 2.3 s).
  Sim sim(
      "foreign",
      {"--rate", "500", "--duration", "2.2", "--seed", "28", "--disconnect-after", "1.0", "--reappear-after", "0.3"},
      "faults:\n  reappear_serial: SIM0000099\n");
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config());
  expect_common(r);
  const auto log = sim.log();
  const auto& st = r.stats.session;
  ASSERT_EQ(log.u("reappears_foreign"), 1u);
  EXPECT_EQ(st.reconnects, 0u);
  EXPECT_GE(st.foreign_devices, 1u);  // tried with backoff while it stays: each refusal counted
  // nothing of the other unit was delivered: every sample is from the first power cycle
  const auto truth = sim.truth_rows();
  const MatchReport m = match(truth, r.samples, 3);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  const std::int64_t back = log.times("reappear_mono_ns").at(0);
  std::size_t after = 0;
  for (const ImuSample& s : r.samples) after += s.host_time_ns > back ? 1 : 0;
  EXPECT_EQ(after, 0u) << "samples delivered from the other device";
  std::printf("[figures] foreign device: %llu refusals in %.1f s\n",
              static_cast<unsigned long long>(st.foreign_devices), 2.2 - 1.3);
}

TEST(FaultMatrix, BaudMismatchIsReportedAsNoLpbusReply) {
  Sim sim("baud", {"--rate", "500", "--duration", "3", "--seed", "29"}, "faults:\n  baud_mismatch: true\n");
  auto transport = transport::make_serial_transport(sim.link, 921600);
  auto cfg = faults_test::matrix_config();
  pipeline::ImuPipeline p(*transport, cfg);
  const Status st = p.start();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("no LPBUS reply on " + sim.link), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("wrong port or baud?"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("none formed an LPBUS frame"), std::string::npos) << st.error().message;
  const auto stats = p.stats().session;
  EXPECT_EQ(stats.samples, 0u);
  EXPECT_EQ(stats.parser.frames_ok, 0u);
  EXPECT_GT(stats.bytes_read, 0u);
  EXPECT_EQ(sim.proc.stop(SIGTERM, 10000), 0);
  EXPECT_GT(sim.log().u("bytes_garbled"), 0u);
}

// ---- the host side misbehaves ----------------------------------------------------------------------------------

TEST(FaultMatrix, ConsumerThatStopsReadingCostsOnlyItsOwnRing) {
  Sim sim("consumer", {"--rate", "500", "--duration", "5", "--seed", "30"});
  auto cfg = faults_test::matrix_config();
  cfg.output_capacity = 256;
  // the consumer reads nothing from 1 s to 3 s (1000 samples for a 256-slot ring)
  const PipelineRun r = run_pipeline(sim, cfg, [](double t) { return t < 1.0 || t > 3.0; });
  expect_common(r);  // the RT loop staged every sample: it was never blocked by the consumer
  const auto& st = r.stats.session;
  EXPECT_GT(r.stats.output_dropped, 500u);
  EXPECT_EQ(r.samples.size() + r.stats.output_dropped, r.stats.rt.processed);
  EXPECT_EQ(r.stats.rt.consumer_dropped[0], r.stats.output_dropped);
  EXPECT_EQ(st.samples_missing, 0u);  // the driver lost nothing: the drops are the consumer's ring's
  ASSERT_FALSE(r.samples.empty());
  EXPECT_GT(r.samples.back().host_time_ns - r.samples.front().host_time_ns, 3'500'000'000) << "reading resumed";
  std::printf("[figures] consumer stopped 2 s: ring drops %llu of %llu staged\n",
              static_cast<unsigned long long>(r.stats.output_dropped),
              static_cast<unsigned long long>(r.stats.rt.processed));
}

namespace {
// A helper process stops this whole process (driver and RT threads included) for ms, then continues it.
pid_t stop_me_for(int ms) {
  const pid_t me = ::getpid();
  const pid_t child = ::fork();
  if (child == 0) {  // async-signal-safe calls only
    ::kill(me, SIGSTOP);
    timespec ts{ms / 1000, static_cast<long>(ms % 1000) * 1'000'000L};
    while (::nanosleep(&ts, &ts) != 0) {
    }
    ::kill(me, SIGCONT);
    ::_exit(0);
  }
  return child;
}
}  // namespace

TEST(FaultMatrix, StarvedDriverLosesNothingTheKernelHeld) {
  Sim sim("starved", {"--rate", "500", "--duration", "4", "--seed", "31"});
  pid_t helper = -1;
  // at 1.5 s the process is stopped for 300 ms (150 frames pile up in the pty)
  const PipelineRun r = run_pipeline(sim, faults_test::matrix_config(), [&helper](double t) {
    if (helper < 0 && t > 1.5) helper = stop_me_for(300);
    return true;
  });
  ASSERT_GT(helper, 0);
  int status = 0;
  ::waitpid(helper, &status, 0);
  expect_common(r);
  expect_intact_delivered(r, sim);  // frames the pty could not take are sent=0 in the truth: counted as missing
  const auto log = sim.log();
  EXPECT_EQ(r.stats.session.reconnects, 0u);
  std::printf("[figures] driver stopped 300 ms: frames the pty refused %llu, driver missing %llu\n",
              static_cast<unsigned long long>(log.u("frames_unsent")),
              static_cast<unsigned long long>(r.stats.session.samples_missing));
}
