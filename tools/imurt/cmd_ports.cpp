// imurt ports: serial ports via libserialport, with USB VID:PID, description, manufacturer and serial.
#include <cstdio>
#include <string>
#include <vector>

#include "commands.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::cli {

void register_ports(CLI::App& app) {
  CLI::App* c = app.add_subcommand("ports", "List serial ports (USB VID:PID, description, manufacturer, serial)");
  c->callback([] {
    const auto listed = transport::list_serial_ports();
    if (!listed) {
      std::fprintf(stderr, "imurt ports: error: %s\n", listed.error().message.c_str());
      throw CLI::RuntimeError(1);
    }
    const std::vector<transport::PortInfo>& ports = *listed;
    if (ports.empty()) {
      std::printf("no serial ports found (a simulator's pty is not listed: pass its path to --port)\n");
      return;
    }
    std::printf("%-20s %-9s %-9s %-34s %-20s %s\n", "PORT", "TRANSPORT", "VID:PID", "DESCRIPTION", "MANUFACTURER",
                "SERIAL");
    for (const auto& p : ports) {
      char vidpid[16] = "-";
      if (p.usb_vid >= 0) std::snprintf(vidpid, sizeof vidpid, "%04x:%04x", p.usb_vid, p.usb_pid);
      std::printf("%-20s %-9s %-9s %-34s %-20s %s\n", p.name.c_str(), p.transport.c_str(), vidpid,
                  p.description.c_str(), p.manufacturer.empty() ? "-" : p.manufacturer.c_str(),
                  p.serial.empty() ? "-" : p.serial.c_str());
    }
  });
}

}  // namespace imurt::cli
