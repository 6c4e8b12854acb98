// The real serial path on a real kernel (label usbserial): Debian's kernel under qemu with QEMU's emulated FTDI
// adapter bound to the real ftdi_sio driver (/dev/ttyUSB0, USB 0403:6001); `imurt sim --connect` on the host end of
// the adapter's chardev; imurt's libserialport transport in the guest. One VM for every case (tests/support/vm.hpp).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "imurt/core/types.hpp"
#include "sim_process.hpp"
#include "truth_match.hpp"
#include "vm.hpp"
#include "vm_environment.hpp"
#include "wire_truth.hpp"

#ifndef IMURT_UDEV_RULE
#error "IMURT_UDEV_RULE: the daemon's udev rule example (tests/vm/usbserial/CMakeLists.txt)"
#endif
#ifndef IMURT_VM_STREAM
#error "IMURT_VM_STREAM: the vm_serial_stream program (tests/vm/usbserial/CMakeLists.txt)"
#endif

using namespace imurt;

namespace {

test::Vm* vm() {
  return test::VmEnvironment::current();
}

constexpr const char* kSerial = "IMURTVM01";
const std::string kByIdName = std::string("/dev/serial/by-id/usb-QEMU_QEMU_USB_SERIAL_") + kSerial + "-if00-port0";

// The simulator on the host end of the adapter: the device is plugged in while it is connected.
struct HostSim {
  std::string truth, faults;
  test::SimProcess proc;
  HostSim(const std::string& name, const std::vector<std::string>& extra) {
    truth = vm()->scratch() + "/" + name + "_truth.csv";
    faults = vm()->scratch() + "/" + name + "_faults.yaml";
    std::vector<std::string> args = {"--truth", truth, "--fault-log", faults};
    args.insert(args.end(), extra.begin(), extra.end());
    started = proc.start_on_socket(vm()->usb_socket(), args);
  }
  bool started = false;
};

// Waits in the guest until the adapter's node (and its udev name) exists.
test::Vm::Run wait_for_device() {
  return vm()->run("for i in $(seq 200); do [ -e " + kByIdName +
                   " ] && [ -e /dev/ttyUSB0 ] && exit 0; sleep 0.05; done; echo 'no ttyUSB0'; ls -l /dev/tty*; exit 1");
}

std::map<std::string, std::string> read_stats(const std::string& path, std::vector<std::string>* events = nullptr) {
  std::map<std::string, std::string> m;
  std::istringstream in(test::Vm::read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    const auto sp = line.find(' ');
    if (sp == std::string::npos) continue;
    const std::string k = line.substr(0, sp), v = line.substr(sp + 1);
    if (events && (k == "node_gone" || k == "node_back")) events->push_back(line);
    m[k] = v;
  }
  return m;
}

std::uint64_t num(const std::map<std::string, std::string>& m, const std::string& k) {
  const auto it = m.find(k);
  return it == m.end() ? ~0ull : std::stoull(it->second);
}

std::vector<ImuSample> read_samples(const std::string& path) {
  const std::string bytes = test::Vm::read_file(path);
  std::vector<ImuSample> v(bytes.size() / sizeof(ImuSample));
  if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(ImuSample));
  return v;
}

struct GuestRun {
  test::Vm::Run run;
  std::vector<ImuSample> samples;
  std::map<std::string, std::string> stats;
  std::vector<std::string> events;
};

// vm_serial_stream in the guest on `port` until the device goes away for good (the simulator's end) or `seconds`.
GuestRun guest_stream(const std::string& name, const std::string& port, const std::string& extra, double seconds) {
  GuestRun g;
  const std::string samples = vm()->scratch() + "/" + name + ".samples",
                    stats = vm()->scratch() + "/" + name + ".stats";
  g.run = vm()->run(std::string(IMURT_VM_STREAM) + " --port " + port + " --samples " + samples + " --stats " + stats +
                        " --seconds " + std::to_string(seconds) + " " + extra,
                    static_cast<int>(seconds) + 120);
  g.samples = read_samples(samples);
  g.stats = read_stats(stats, &g.events);
  return g;
}

}  // namespace

TEST(UsbSerial, PortsListsTheAdapterWithItsUsbIdsDescriptionAndSerial) {
  HostSim sim("ports", {"--rate", "100", "--duration", "0"});
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  const auto r = vm()->run(std::string(IMURT_CLI) + " ports");
  ASSERT_EQ(r.status, 0) << r.err;
  std::string line;
  std::istringstream in(r.out);
  std::string usb_line;
  while (std::getline(in, line))
    if (line.rfind("/dev/ttyUSB0", 0) == 0) usb_line = line;
  ASSERT_FALSE(usb_line.empty()) << r.out;
  EXPECT_NE(usb_line.find(" usb "), std::string::npos) << usb_line;
  EXPECT_NE(usb_line.find("0403:6001"), std::string::npos) << usb_line;  // FTDI FT232
  EXPECT_NE(usb_line.find("QEMU USB SERIAL"), std::string::npos) << usb_line;
  EXPECT_NE(usb_line.find(kSerial), std::string::npos) << usb_line;
}

// configure + stream through libserialport, every sample once, in order, bit-identical to the simulator's truth;
// the port named three ways: its node, its USB serial number, its udev by-id link.
struct StreamCase {
  const char* name;
  std::uint32_t rate;
  const char* port;  // "usb:" + serial is filled in
};

class UsbSerialStream : public ::testing::TestWithParam<StreamCase> {};

TEST_P(UsbSerialStream, EverySampleArrivesOnceInOrderBitIdentical) {
  const StreamCase& c = GetParam();
  std::string port = c.port;
  if (port == "usb:") port += kSerial;
  if (port == "by-id") port = kByIdName;
  HostSim sim(c.name, {"--rate", std::to_string(c.rate), "--duration", "6", "--seed", "21"});
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  // Until the simulator ends (its socket closes: the adapter unplugs, the session sees the hang-up).
  const GuestRun g = guest_stream(
      c.name, port, "--transport serialport --rate " + std::to_string(c.rate) + " --stop-after-hangups 1", 30);
  EXPECT_EQ(sim.proc.wait(30000), 0);
  ASSERT_EQ(g.run.status, 0) << g.run.out << g.run.err;
  const auto truth = test::read_wire_truth(sim.truth);
  ASSERT_GT(truth.size(), c.rate * 5u);
  const test::MatchReport m = test::match(truth, g.samples, 16);
  EXPECT_GT(m.matched, c.rate * 2u) << "the guest starts a few seconds into the simulator's run";
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  EXPECT_EQ(num(g.stats, "gaps"), 0u);
  EXPECT_EQ(num(g.stats, "bad_checksum") + num(g.stats, "bad_terminator"), 0u);
  EXPECT_EQ(num(g.stats, "ring_overflows") + num(g.stats, "output_dropped"), 0u);
  EXPECT_EQ(num(g.stats, "reconnects"), 0u);
  EXPECT_EQ(num(g.stats, "hangups"), 1u) << "the simulator's end unplugs the adapter";
  EXPECT_EQ(g.stats.count("error"), 0u) << g.stats.at("error");
  for (std::size_t i = 1; i < g.samples.size(); ++i) {
    EXPECT_EQ(g.samples[i].sequence, g.samples[i - 1].sequence + 1);
    EXPECT_GT(g.samples[i].sensor_time_ns, g.samples[i - 1].sensor_time_ns);
  }
  const std::string& note = g.stats.at("note");  // "... 16 ms -> 1 ms" on a fresh adapter, "... 1 ms" once set
  EXPECT_EQ(note.rfind("FTDI latency timer ", 0), 0u) << note;
  EXPECT_EQ(note.substr(note.size() - 5), " 1 ms") << note;
}

INSTANTIATE_TEST_SUITE_P(Ports, UsbSerialStream,
                         ::testing::Values(StreamCase{"node_100hz", 100, "/dev/ttyUSB0"},
                                           StreamCase{"serial_500hz", 500, "usb:"},
                                           StreamCase{"byid_500hz", 500, "by-id"}),
                         [](const ::testing::TestParamInfo<StreamCase>& i) { return std::string(i.param.name); });

TEST(UsbSerial, HotplugReconnectsByItselfWithinOneSecondOfTheDevicesReturn) {
  // Unplugged after 4 s for 1.5 s (the host end closes: ttyUSB0 disappears), then plugged back (a power-up) until
  // the simulator's end at 10 s (the second hang-up).
  HostSim sim("hotplug", {"--rate", "200", "--duration", "10", "--seed", "5", "--disconnect-after", "4",
                          "--reappear-after", "1.5"});
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  const GuestRun g = guest_stream("hotplug", std::string("usb:") + kSerial,
                                  "--transport serialport --rate 200 --watch /dev/ttyUSB0 --stop-after-hangups 2", 30);
  EXPECT_EQ(sim.proc.wait(30000), 0);
  ASSERT_EQ(g.run.status, 0) << g.run.out << g.run.err;
  const auto truth = test::read_wire_truth(sim.truth);
  const test::MatchReport m = test::match(truth, g.samples, 16);
  EXPECT_EQ(m.unknown, 0u);
  EXPECT_EQ(m.intact_missed, 0u);
  EXPECT_EQ(m.value_mismatch, 0u);
  const auto faults = test::Vm::read_file(sim.faults);
  ASSERT_NE(faults.find("reappears: 1"), std::string::npos) << faults;
  EXPECT_EQ(num(g.stats, "hangups"), 2u) << "the unplug, and the simulator's end";
  EXPECT_EQ(num(g.stats, "reconnects"), 1u);
  EXPECT_EQ(num(g.stats, "sensor_resets"), 1u);
  EXPECT_GE(num(g.stats, "samples_missing"), 200u) << "1.5 s unplugged at 200 Hz";
  // The node went and came back (and went again at the end); the first sample after its return came within 1 s.
  ASSERT_GE(g.events.size(), 2u) << testing::PrintToString(g.events);
  ASSERT_EQ(g.events[0].rfind("node_gone ", 0), 0u);
  ASSERT_EQ(g.events[1].rfind("node_back ", 0), 0u);
  const Nanoseconds back = std::stoll(g.events[1].substr(10));
  Nanoseconds first_after = 0;
  for (const ImuSample& s : g.samples)
    if (s.host_time_ns > back) {
      first_after = s.host_time_ns;
      break;
    }
  ASSERT_GT(first_after, 0) << "no sample after the device came back";
  const double recovery_s = static_cast<double>(first_after - back) * 1e-9;
  std::printf("hotplug: first sample %.3f s after /dev/ttyUSB0 came back\n", recovery_s);
  EXPECT_LT(recovery_s, 1.0);
}

TEST(UsbSerial, LatencyTimerIsSetToOneMsReportedAndLeftAloneWhenAsked) {
  HostSim sim("latency", {"--rate", "100", "--duration", "0"});
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  const std::string attr = "/sys/bus/usb-serial/devices/ttyUSB0/latency_timer";
  const std::string cli = IMURT_CLI;
  auto r = vm()->run("echo 16 > " + attr + " && " + cli +
                     " stream --port /dev/ttyUSB0 --duration 1 >/dev/null && cat " + attr);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("/dev/ttyUSB0: FTDI latency timer 16 ms -> 1 ms"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "1\n");
  r = vm()->run("echo 16 > " + attr + " && " + cli + " stream --port " + kByIdName +
                " --latency-timer 0 --duration 1 >/dev/null && cat " + attr);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("FTDI latency timer 16 ms\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "16\n");
  // A port without the attribute (the 16550 console) is opened and left alone: no note.
  r = vm()->run(std::string(IMURT_VM_STREAM) + " --open-only --port /dev/ttyS0 --transport serialport");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_EQ(r.out, "opened\nnote \n");
  EXPECT_NE(sim.proc.stop(), -1);
}

TEST(UsbSerial, OpenErrorsReadTheSameThroughLibserialportAndTermios) {
  HostSim sim("errors", {"--rate", "100", "--duration", "0"});
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  const std::string open = std::string(IMURT_VM_STREAM) + " --open-only --transport ";
  const std::string as_nobody = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  auto both = [&](const std::string& prefix, const std::string& port) {
    const auto sp = vm()->run(prefix + open + "serialport --port " + port);
    const auto tt = vm()->run(prefix + open + "termios --port " + port);
    EXPECT_EQ(sp.status, 1) << sp.out << sp.err;
    EXPECT_EQ(tt.status, 1) << tt.out << tt.err;
    EXPECT_EQ(sp.out, tt.out);
    return sp.out;
  };
  // Vanished / never there.
  EXPECT_EQ(both("", "/dev/ttyUSB7"), "serial port /dev/ttyUSB7 does not exist\n");
  // Permission: the node as udev leaves it without a dialout rule for this user.
  ASSERT_EQ(vm()->run("chmod 0600 /dev/ttyUSB0").status, 0);
  EXPECT_EQ(both(as_nobody, "/dev/ttyUSB0"),
            "cannot open /dev/ttyUSB0: Permission denied (add the user to the dialout group, or see the udev rule in "
            "docs/daemon.md)\n");
  // Busy: another program holds it (TIOCEXCL); root would be let through, so both run as an ordinary user.
  ASSERT_EQ(vm()->run("chmod 0666 /dev/ttyUSB0").status, 0);
  for (const char* holder : {"serialport", "termios"}) {
    const std::string pid = vm()->scratch() + "/holder.pid";
    const int id = vm()->start(as_nobody + open + holder + " --port /dev/ttyUSB0 --hold 60 > /dev/null & echo $! > " +
                               pid + "; for i in $(seq 100); do sleep 0.1; " + as_nobody + open +
                               "termios --port /dev/ttyUSB0 | grep -q busy && exit 0; done; exit 1");
    ASSERT_EQ(vm()->wait(id, 60).status, 0) << "the holder never got the port";
    EXPECT_EQ(both(as_nobody, "/dev/ttyUSB0"),
              "cannot open /dev/ttyUSB0: Device or resource busy (another program has it open)\n")
        << "held by the " << holder << " transport";
    ASSERT_EQ(vm()->run("kill $(cat " + pid + ") && sleep 0.3").status, 0);
  }
  EXPECT_NE(sim.proc.stop(), -1);
}

// The daemon's udev rule (tools/imurtd/systemd/99-imurt.rules) with this adapter's serial number, installed in the
// guest's /run/udev/rules.d: at plug-in it makes /dev/imu and sets the FTDI latency timer to 1 ms; the driver opens
// /dev/imu and streams.
TEST(UsbSerial, TheDaemonsUdevRuleNamesTheImuAndSetsTheLatencyTimer) {
  const std::string rule = test::Vm::read_file(IMURT_UDEV_RULE);
  ASSERT_NE(rule.find("REPLACE-WITH-USB-SERIAL"), std::string::npos) << IMURT_UDEV_RULE;
  std::string ours = rule;
  for (std::size_t p; (p = ours.find("REPLACE-WITH-USB-SERIAL")) != std::string::npos;)
    ours.replace(p, std::strlen("REPLACE-WITH-USB-SERIAL"), kSerial);
  const std::string staged = vm()->scratch() + "/99-imurt.rules";
  {
    std::FILE* f = std::fopen(staged.c_str(), "w");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fwrite(ours.data(), 1, ours.size(), f), ours.size());
    ASSERT_EQ(std::fclose(f), 0);
  }
  ASSERT_EQ(vm()->run("mkdir -p /run/udev/rules.d && cp " + staged + " /run/udev/rules.d/ && udevadm control --reload")
                .status,
            0);
  HostSim sim("udev", {"--rate", "200", "--duration", "5", "--seed", "8"});  // plugged in now: the rule applies
  ASSERT_TRUE(sim.started) << sim.proc.first_line();
  ASSERT_EQ(wait_for_device().status, 0);
  const auto r = vm()->run(
      "udevadm settle && readlink /dev/imu && stat -c '%G %a' /dev/ttyUSB0 && "
      "cat /sys/bus/usb-serial/devices/ttyUSB0/latency_timer");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_EQ(r.out, "ttyUSB0\ndialout 660\n1\n");
  const GuestRun g = guest_stream("udev", "/dev/imu", "--transport auto --rate 200 --stop-after-hangups 1", 30);
  EXPECT_EQ(sim.proc.wait(30000), 0);
  ASSERT_EQ(g.run.status, 0) << g.run.out << g.run.err;
  const test::MatchReport m = test::match(test::read_wire_truth(sim.truth), g.samples, 16);
  EXPECT_GT(m.matched, 200u);
  EXPECT_EQ(m.unknown + m.intact_missed + m.value_mismatch, 0u);
  EXPECT_EQ(g.stats.at("note"), "FTDI latency timer 1 ms") << "udev set it already";
  ASSERT_EQ(vm()->run("rm /run/udev/rules.d/99-imurt.rules && udevadm control --reload").status, 0);
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // The USB host controller and the FTDI driver from the kernel's own modules, and udev (the host's) for the
  // /dev/serial/by-id names and permissions, as on a robot computer.
  ::testing::AddGlobalTestEnvironment(new test::VmEnvironment(
      {.name = "usbserial", .usb_serial = true, .usb_serial_number = kSerial},
      "modprobe xhci_pci && modprobe ftdi_sio && /lib/systemd/systemd-udevd --daemon && udevadm trigger && "
      "udevadm settle"));
  return RUN_ALL_TESTS();
}
