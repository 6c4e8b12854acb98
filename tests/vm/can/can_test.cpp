// SocketCAN on a real kernel (label can): Debian's kernel under qemu (tests/support/vm.hpp) with the can, can-raw and
// vcan modules. In the guest: the CanSource test program (socketcan_test.cpp: every sample once, error frames by
// class, interface down/up and removal), and the CLI end to end: `imurt sim --can` -> vcan -> `imurt stream --can`
// (every sample once, in order, the simulator's truth) while `imurt record --can` writes a candump log that
// `imurt replay --format candump` decodes to the same rows. One VM for every case.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "euroc_truth.hpp"
#include "sim_process.hpp"
#include "vm.hpp"
#include "vm_environment.hpp"
#include "wire_truth.hpp"

#if !defined(IMURT_CAN_SOCKETCAN) || !defined(IMURT_VM_VCAN)
#error "IMURT_CAN_SOCKETCAN, IMURT_VM_VCAN: the guest programs (tests/vm/can/CMakeLists.txt)"
#endif

using namespace imurt;

namespace {

test::Vm* vm() {
  return test::VmEnvironment::current();
}

}  // namespace

TEST(VmCan, CanSourceOnVcanEverySampleOnceErrorFramesAndInterfaceChangesSurvived) {
  const auto r = vm()->run(std::string("IMURT_CAN_IFACE=vcan0 ") + IMURT_CAN_SOCKETCAN + " 2>&1", 300);
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("[  PASSED  ] 2 tests"), std::string::npos) << r.out;
}

struct CliCase {
  const char* name;
  const char* iface;
  std::vector<std::string> flags;  // the same --can-* on sim, stream and replay
};

class VmCanCli : public ::testing::TestWithParam<CliCase> {};

TEST_P(VmCanCli, SimThroughVcanToStreamAndRecordReplaysTheSameRows) {
  const CliCase& c = GetParam();
  const std::string dir = vm()->scratch() + "/" + c.name, cli = IMURT_CLI;
  std::string flags;
  for (const auto& f : c.flags) flags += " " + f;
  const std::string iface = c.iface;
  // stream and record listen first, then the simulator sends 3 s. The stream's socket is bound after its mlockall,
  // which in the guest takes ~15 s (every page of the 9p-mapped binary and libraries is read in): the sim starts
  // once the stream's kernel filter (exact ids: the rx_sff list) shows in /proc/net/can/rcvlist_sff (and the recorder's
  // banner is out).
  const std::string cmd = "mkdir -p " + dir + " && " + IMURT_VM_VCAN + " add " + iface + " && cd " + dir + " && (" +
                          cli + " stream --can " + iface + " --rate 200 --duration 40 --csv out.csv" + flags +
                          " 2> stream.err & s=$!;" + cli + " record --can " + iface +
                          " -o rec.log --duration 40 2> record.err & r=$!;" + " for i in $(seq 600); do grep -q ' " +
                          iface + " ' /proc/net/can/rcvlist_sff && grep -q 'imurt record: " + iface +
                          " ->' record.err && break; sleep 0.05; done; " + cli + " sim --can " + iface +
                          " --rate 200 --duration 3 --seed 5 --profile static --truth truth.csv" + flags +
                          " 2> sim.err; sleep 0.5; kill -TERM $s $r; wait $s && wait $r)";
  const auto r = vm()->run(cmd, 240);
  ASSERT_EQ(r.status, 0) << r.out << r.err << test::Vm::read_file(dir + "/stream.err")
                         << test::Vm::read_file(dir + "/sim.err");
  const std::string stream_err = test::Vm::read_file(dir + "/stream.err");
  const auto truth = test::read_wire_truth(dir + "/truth.csv");
  ASSERT_EQ(truth.size(), 600u) << test::Vm::read_file(dir + "/sim.err");
  const std::vector<ImuSample> got = test::read_euroc_csv(dir + "/out.csv");
  test::expect_rows_match_sent_truth(got, truth, c.name);
  // The candump log the recorder wrote replays (on the host) to the same values, row for row.
  const std::string replayed = dir + "/replay.csv";
  std::vector<std::string> rep = {"replay", dir + "/rec.log", "--format", "candump", "--rate",
                                  "200",    "--csv",          replayed};
  rep.insert(rep.end(), c.flags.begin(), c.flags.end());
  const test::CliResult rr = test::run_cli(rep);
  ASSERT_EQ(rr.exit_code, 0) << rr.out << rr.err;
  const std::vector<ImuSample> again = test::read_euroc_csv(replayed);
  ASSERT_EQ(again.size(), got.size()) << stream_err;
  for (std::size_t i = 0; i < got.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(again[i].acc[k], got[i].acc[k]) << c.name << " row " << i;
      EXPECT_EQ(again[i].gyr[k], got[i].gyr[k]) << c.name << " row " << i;
    }
    // The log keeps the kernel's receive times on CLOCK_REALTIME in microseconds (candump's convention), the stream
    // maps them on CLOCK_MONOTONIC: the sensor times agree up to that constant offset, to well under 1 ms.
    EXPECT_NEAR(static_cast<double>((again[i].sensor_time_ns - again[0].sensor_time_ns) -
                                    (got[i].sensor_time_ns - got[0].sensor_time_ns)),
                0.0, 1e6)
        << c.name << " row " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, VmCanCli,
    ::testing::Values(CliCase{"sequential32", "vcan1", {"--can-mode", "sequential", "--can-precision", "32"}},
                      CliCase{"canopen16", "vcan2", {"--can-mode", "canopen", "--can-precision", "16"}}),
    [](const ::testing::TestParamInfo<CliCase>& i) { return std::string(i.param.name); });

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::AddGlobalTestEnvironment(
      new test::VmEnvironment({.name = "can"}, "modprobe can && modprobe can_raw && modprobe vcan"));
  return RUN_ALL_TESTS();
}
