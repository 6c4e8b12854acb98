// Figures, not a test: LPBUS command round trips through QEMU's FTDI adapter in the VM with the adapter's latency
// timer at 16 ms (the FTDI default) and at 1 ms (what imurt sets), run alternately, side by side.
//   build/release/tests/vm/usbserial/vm_serial_latency [ROUNDS] [REQUESTS]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sim_process.hpp"
#include "vm.hpp"

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 3;
  const int requests = argc > 2 ? std::atoi(argv[2]) : 200;
  imurt::test::Vm vm;
  if (!vm.boot({.name = "latency", .usb_serial = true})) {
    std::fprintf(stderr, "vm_serial_latency: %s\n", vm.why().c_str());
    return 1;
  }
  auto setup = vm.run("modprobe xhci_pci && modprobe ftdi_sio");
  imurt::test::SimProcess sim;
  if (setup.status != 0 || !sim.start_on_socket(vm.usb_socket(), {"--rate", "100", "--duration", "0"})) {
    std::fprintf(stderr, "vm_serial_latency: set-up failed: %s\n", setup.err.c_str());
    return 1;
  }
  (void)vm.run("for i in $(seq 200); do [ -e /dev/ttyUSB0 ] && exit 0; sleep 0.05; done; exit 1");
  std::printf("kernel %s, %d requests per run (GET_FIRMWARE_INFO -> reply), round trip in us: p50 p90 p99 max\n",
              vm.kernel_release().c_str(), requests);
  for (int r = 0; r < rounds; ++r) {
    for (const int ms : {16, 1}) {
      const auto run = vm.run(std::string(IMURT_VM_STREAM) + " --rtt " + std::to_string(requests) +
                              " --port /dev/ttyUSB0 --latency-timer " + std::to_string(ms));
      std::printf("latency timer %2d ms: %s", ms, run.status == 0 ? run.out.c_str() : (run.out + run.err).c_str());
    }
  }
  return 0;
}
