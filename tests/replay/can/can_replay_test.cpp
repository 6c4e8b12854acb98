// IG1-CAN logs decoded through the CAN source, corrector and EuRoC writer: every sample the simulator sent arrives
// once, in order, with the simulator's values; broken cycles, foreign nodes and error frames are counted.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "euroc_truth.hpp"
#include "imurt/can_source/can_source.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/pipeline/can_pipeline.hpp"
#include "temp_files.hpp"
#include "wire_truth.hpp"

using namespace imurt;

namespace {

const std::string kFixtures = std::string(IMURT_SOURCE_DIR) + "/tests/replay/can/fixtures/";

// The fixture's device configuration (fixtures/make_fixtures.sh).
can::CanConfig fixture_config() {
  can::CanConfig c;
  c.mode = can::Mode::kSequential;
  c.node_id = 2;
  c.precision = can::Precision::k32;
  c.mapping = {4, 5, 6, 31, 32, 33, 45};
  c.rate_hz = 50;
  return c;
}

struct Replayed {
  std::vector<ImuSample> samples;
  can_source::CanSourceCounters stats;
  bool ok = false;
};

Replayed replay(const std::string& log, const can::CanConfig& cfg, bool paced = false) {
  Replayed r;
  pipeline::CanPipelineConfig pc;
  pc.source.can = cfg;
  pc.source.reconnect = false;
  can_source::CandumpReplayLink link(log, paced);
  pipeline::InlineCanPipeline p(link, pc, [&](const ImuSample& s) { r.samples.push_back(s); });
  r.ok = static_cast<bool>(p.run());
  r.stats = p.source().stats();
  return r;
}

// Every sent truth row once, in order, with the same values; unsent rows absent.
void expect_matches_truth(const std::vector<ImuSample>& got, const std::vector<test::WireTruthRow>& truth) {
  std::vector<test::WireTruthRow> sent;
  for (const auto& t : truth) {
    if (t.sent) sent.push_back(t);
  }
  ASSERT_FALSE(sent.empty());
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].sequence, sent[i].frame) << i;  // the index counts the missing cycles too
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(got[i].acc[static_cast<std::size_t>(k)], sent[i].acc[k]) << i;
      EXPECT_FLOAT_EQ(got[i].gyr[static_cast<std::size_t>(k)], sent[i].gyr[k]) << i;
    }
    if (i > 0) {
      EXPECT_GT(got[i].sensor_time_ns, got[i - 1].sensor_time_ns);
    }
    EXPECT_TRUE(got[i].flags & kFlagCorrected);
  }
}

}  // namespace

TEST(CanReplay, LogWrittenByCanUtilsDecodesToTheSimulatorTruth) {
  const Replayed r = replay(kFixtures + "seq32_canutils.log", fixture_config());
  ASSERT_TRUE(r.ok);
  const auto truth = test::read_wire_truth(kFixtures + "seq32_truth.csv");
  ASSERT_EQ(truth.size(), 50u);
  expect_matches_truth(r.samples, truth);
  std::uint64_t unsent = 0;
  for (const auto& t : truth) unsent += t.sent ? 0 : 1;
  const can::DecoderCounters& d = r.stats.decoder;
  EXPECT_EQ(d.incomplete_cycles, unsent);
  EXPECT_EQ(d.out_of_order, 0u);
  EXPECT_EQ(d.foreign_node, 4u * 50u);  // node 10 sends every cycle too
  EXPECT_EQ(d.error_frames, 3u);        // asc2log writes error frames as bus errors
  EXPECT_EQ(d.err_protocol, 3u);
  EXPECT_EQ(d.heartbeats, 1u);
  EXPECT_EQ(d.samples_missing, unsent);
}

TEST(CanReplay, WrongNodeGivesNothingAndSaysSo) {
  can::CanConfig c = fixture_config();
  c.node_id = 3;
  const Replayed r = replay(kFixtures + "seq32_canutils.log", c);
  EXPECT_TRUE(r.samples.empty() || r.stats.decoder.incomplete_cycles > 0);
  const test::CliRun cli =
      test::run_cli({"replay", kFixtures + "seq32_canutils.log", "--format", "candump", "--can-mode", "sequential",
                     "--can-node-id", "60", "--can-precision", "32", "--csv", test::temp_path("can_replay", "x.csv")});
  EXPECT_EQ(cli.exit_code, 1) << cli.output;
  EXPECT_NE(cli.output.find("no complete cycle"), std::string::npos) << cli.output;
}

TEST(CanReplay, PacedReplayTakesTheRecordedTime) {
  const std::string log = test::temp_path("can_replay", "paced.log");
  ASSERT_EQ(test::run_cli({"sim", "--candump", log, "--duration", "0.3", "--rate", "100"}).exit_code, 0);
  const Nanoseconds t0 = monotonic_now();
  can::CanConfig c;
  const Replayed r = replay(log, c, true);
  const double s = static_cast<double>(monotonic_now() - t0) * 1e-9;
  EXPECT_EQ(r.samples.size(), 30u);
  EXPECT_GT(s, 0.25);
  EXPECT_LT(s, 3.0);
}

TEST(CanReplay, CandumpFileErrorsNameFileAndLine) {
  const std::string log = test::temp_path("can_replay", "bad.log");
  test::write_text(log, "(1.000000) can0 181#00\n\n(1.000100) can0 181##100\n");
  auto frames = can_source::read_candump(log);
  ASSERT_FALSE(frames);
  EXPECT_NE(frames.error().message.find("bad.log:3: CAN FD frame"), std::string::npos) << frames.error().message;
  auto missing = can_source::read_candump(log + ".none");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("cannot open"), std::string::npos);
}

TEST(CanReplay, RecordFormatRoundTripsThroughTheWriter) {
  const std::string log = test::temp_path("can_replay", "rt.log");
  const auto frames = can_source::read_candump(kFixtures + "seq32_canutils.log");
  ASSERT_TRUE(frames);
  can_source::CandumpWriter w;
  ASSERT_TRUE(w.open(log, "can0"));
  for (const can::Frame& f : *frames) w.write(f, f.rx_time_ns);
  ASSERT_TRUE(w.close());
  const auto back = can_source::read_candump(log);
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), frames->size());
  for (std::size_t i = 0; i < back->size(); ++i) {
    EXPECT_EQ((*back)[i].id, (*frames)[i].id);
    EXPECT_EQ((*back)[i].err, (*frames)[i].err);
    EXPECT_EQ((*back)[i].data, (*frames)[i].data);
    EXPECT_EQ((*back)[i].rx_time_ns, (*frames)[i].rx_time_ns);
  }
  EXPECT_EQ(replay(log, fixture_config()).samples.size(),
            replay(kFixtures + "seq32_canutils.log", fixture_config()).samples.size());
}

// `imurt sim --candump` -> `imurt replay --format candump`: the CSV has every sent sample once, in order, with the
// truth's values, for each mode, precision and fault mix.
struct SimCase {
  const char* name;
  std::vector<std::string> flags;  // the --can-* flags given to both
  std::vector<std::string> faults;
};

class CanSimReplay : public ::testing::TestWithParam<SimCase> {};

TEST_P(CanSimReplay, EverySampleOnceInOrderAsTheTruthSays) {
  const SimCase& c = GetParam();
  const std::string log = test::temp_path("can_sim_replay", std::string(c.name) + ".log");
  const std::string truth = test::temp_path("can_sim_replay", std::string(c.name) + "_truth.csv");
  const std::string csv = test::temp_path("can_sim_replay", std::string(c.name) + ".csv");
  std::vector<std::string> sim = {"sim",    "--candump", log,         "--truth", truth,    "--duration", "3",
                                  "--rate", "200",       "--profile", "static",  "--seed", "5"};
  sim.insert(sim.end(), c.flags.begin(), c.flags.end());
  sim.insert(sim.end(), c.faults.begin(), c.faults.end());
  const test::CliRun s = test::run_cli(sim);
  ASSERT_EQ(s.exit_code, 0) << s.output;
  std::vector<std::string> rep = {"replay", log, "--format", "candump", "--rate", "200", "--csv", csv, "--stats"};
  rep.insert(rep.end(), c.flags.begin(), c.flags.end());
  const test::CliRun r = test::run_cli(rep);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("acc: acc raw"), std::string::npos) << r.output;  // which channels fed the sample
  const std::vector<ImuSample> got = test::read_euroc_csv(csv);
  const auto rows = test::read_wire_truth(truth);
  ASSERT_EQ(rows.size(), 600u);
  test::expect_rows_match_sent_truth(got, rows, c.name);
  std::size_t sent = 0;
  for (const auto& t : rows) sent += t.sent ? 1 : 0;
  if (std::string(c.name) == "faults") {
    EXPECT_LT(sent, rows.size());  // the faults did drop cycles
    EXPECT_NE(r.output.find("foreign node               2400"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("error frames               29"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("heartbeats                 6\n"), std::string::npos) << r.output;  // code 0: 0.5 s
  } else {
    EXPECT_EQ(sent, rows.size());
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, CanSimReplay,
                         ::testing::Values(SimCase{"canopen16", {}, {}},
                                           SimCase{"sequential32",
                                                   {"--can-mode", "sequential", "--can-node-id", "9", "--can-precision",
                                                    "32"},
                                                   {}},
                                           SimCase{"canopen16_rad",
                                                   {"--can-node-id", "127", "--gyro-unit", "rad", "--can-scales",
                                                    "gyro=1000", "--can-mapping", "0,1,2,3,0,7,8,9,45"},
                                                   {"--can-jitter", "0.001"}},
                                           SimCase{"faults",
                                                   {"--can-mode", "sequential", "--can-start-id", "0x300"},
                                                   {"--can-drop-rate", "0.02", "--can-error-every", "0.1",
                                                    "--can-foreign-node", "20", "--can-heartbeat", "0"}}),
                         [](const ::testing::TestParamInfo<SimCase>& i) { return std::string(i.param.name); });
