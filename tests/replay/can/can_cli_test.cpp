// The --can-* flags refuse bad values naming the flag and the accepted range (exit 2 for the ranges the parser
// checks, 1 for what is checked with the rest of the configuration; docs/errors.md); the
// SocketCAN paths fail with the interface and errno when the interface cannot be opened.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "cli_run.hpp"
#include "temp_files.hpp"

namespace {

struct Bad {
  std::vector<std::string> flags;
  const char* says;
  int exit_code = 1;  // 2: refused by the parser (a range it checks)
};

}  // namespace

TEST(CanCli, BadValuesAreRefusedNamingTheFlag) {
  const std::string log = imurt::test::temp_path("can_cli", "a.log");
  ASSERT_EQ(imurt::test::run_cli({"sim", "--candump", log, "--duration", "0.1"}).exit_code, 0);
  const std::vector<Bad> bad = {
      {{"--can-mode", "j1939"}, "--can-mode 'j1939': expected canopen or sequential"},
      {{"--can-node-id", "0"}, "--can-node-id '0': expected a CAN node id in [1, 127]", 2},
      {{"--can-node-id", "128"}, "--can-node-id '128': expected a CAN node id in [1, 127]", 2},
      {{"--can-node-id", "x"}, "--can-node-id 'x': expected a CAN node id in [1, 127]", 2},
      {{"--can-start-id", "0x800"}, "--can-start-id '0x800': expected an 11-bit CAN id in [0, 2047]", 2},
      {{"--can-mode", "sequential", "--can-start-id", "0x7FE"}, "--can-start-id 2046 with node id 1"},
      {{"--can-precision", "24"}, "--can-precision '24': expected a CAN data precision in bits, one of 16 or 32", 2},
      {{"--can-mapping", "1,2,99"}, "--can-mapping '1,2,99': channel 3 '99': expected an IG1 code 0..45"},
      {{"--can-precision", "32", "--can-mapping", "1,2,3,7,8,9,0,0,45"}, "channel 9 (temperature) does not travel"},
      {{"--can-mapping", "44,45"}, "--can-mapping: maps no complete acc or gyro triad"},
      {{"--can-scales", "acc=0"}, "--can-scales 'acc=0': expected KEY=VALUE, VALUE a 16-bit scale in (0, 1e9]"},
      {{"--can-scales", "acc=inf"}, "--can-scales 'acc=inf'"},
      {{"--can-scales", "spin=2"}, "unknown key 'spin'"},
      {{"--gyro-unit", "grad"}, "--gyro-unit 'grad': expected deg or rad"},
      {{"--rate", "2000"}, "--rate 2000"},
  };
  for (const Bad& b : bad) {
    for (const char* cmd : {"replay", "sim"}) {
      std::vector<std::string> args = {cmd};
      if (std::string(cmd) == "replay") {
        args.insert(args.end(), {log, "--format", "candump"});
      } else {
        args.insert(args.end(), {"--candump", imurt::test::temp_path("can_cli", "b.log"), "--duration", "0.1"});
      }
      args.insert(args.end(), b.flags.begin(), b.flags.end());
      const imurt::test::CliRun r = imurt::test::run_cli(args);
      EXPECT_EQ(r.exit_code, b.exit_code) << cmd << " " << b.flags[0] << ": " << r.output;
      EXPECT_NE(r.output.find(b.says), std::string::npos) << cmd << ": " << r.output;
    }
  }
  const imurt::test::CliRun fd = imurt::test::run_cli(
      {"sim", "--candump", log, "--duration", "0.1", "--can-mode", "sequential", "--can-foreign-node", "2"});
  EXPECT_EQ(fd.exit_code, 1);
  EXPECT_NE(fd.output.find("overlap"), std::string::npos) << fd.output;
  const imurt::test::CliRun both = imurt::test::run_cli({"stream", "--port", "/dev/null", "--can", "vcan0"});
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.output.find("exactly one of --port"), std::string::npos) << both.output;
  // Flags of one link are refused on the other, never ignored.
  const std::vector<std::pair<std::vector<std::string>, const char*>> misplaced = {
      {{"replay", log, "--can-node-id", "3"}, "--can-node-id describes a candump log: add --format candump"},
      {{"sim", "--out", imurt::test::temp_path("can_cli", "x.raw"), "--duration", "0.1", "--can-drop-rate", "0.1"},
       "--can-drop-rate is a CAN output setting: add --candump FILE or --can IFACE"},
      {{"stream", "--can", "vcan0", "--mask", "0x1"}, "--mask is an LPBUS setting: it does not apply to --can vcan0"},
      {{"stream", "--port", "/dev/null", "--can-mode", "sequential"}, "--can-mode with --port needs --set-can-output"},
  };
  for (const auto& [args, says] : misplaced) {
    const imurt::test::CliRun r = imurt::test::run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
  }
  const imurt::test::CliRun bitrate =
      imurt::test::run_cli({"stream", "--port", "/dev/null", "--set-can-output", "--can-bitrate", "300"});
  EXPECT_EQ(bitrate.exit_code, 2) << bitrate.output;
  EXPECT_NE(
      bitrate.output.find("--can-bitrate '300': expected a CAN bit rate in kbit/s, one of 125, 250, 500, 800 or 1000"),
      std::string::npos)
      << bitrate.output;
  const imurt::test::CliRun fmt = imurt::test::run_cli({"replay", log, "--format", "asc"});
  EXPECT_EQ(fmt.exit_code, 1);
  EXPECT_NE(fmt.output.find("--format 'asc': expected capture"), std::string::npos) << fmt.output;
}

TEST(CanCli, SocketCanFailuresNameTheInterfaceAndTheReason) {
  // Here (no AF_CAN) the socket itself fails; on a kernel with CAN the interface does not exist. Either way the
  // message names the interface and the errno text, and the command fails.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"stream", "--can", "imurtnone0", "--duration", "0.2"},
        std::vector<std::string>{"record", "--can", "imurtnone0", "-o", imurt::test::temp_path("can_cli", "r.log")},
        std::vector<std::string>{"sim", "--can", "imurtnone0", "--duration", "0.2"}}) {
    const imurt::test::CliRun r = imurt::test::run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.output;
    EXPECT_NE(r.output.find("imurtnone0: "), std::string::npos) << r.output;
    const bool no_af = r.output.find("Address family not supported") != std::string::npos;
    const bool no_dev = r.output.find("no such CAN interface: No such device") != std::string::npos;
    EXPECT_TRUE(no_af || no_dev) << r.output;
  }
}
