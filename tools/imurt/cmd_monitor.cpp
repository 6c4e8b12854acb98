// imurt monitor: a terminal view of a running imurtd, from its local socket (docs/daemon.md): per IMU its level,
// rate, drops, last values and live Allan estimates, redrawn in place on a TTY at each diagnostics round (1 Hz).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/daemon/json_lines.hpp"
#include "imurt/daemon/local_socket.hpp"
#include "signals.hpp"

namespace imurt::cli {

namespace {

struct MonitorOptions {
  std::string socket = "/run/imurt/imurt.sock";
  std::uint64_t rounds = 0;  ///< 0: until Ctrl-C or the daemon ends
};

struct View {
  daemon::DiagLine diag;
  daemon::ImuLine last;
  bool have_sample = false;
};

std::string value(const daemon::DiagLine& d, const std::string& key) {
  for (const auto& kv : d.values)
    if (kv.key == key) return kv.value;
  return "-";
}

std::uint64_t number(const daemon::DiagLine& d, const std::string& key) {
  const std::string v = value(d, key);
  return v == "-" ? 0 : std::strtoull(v.c_str(), nullptr, 10);
}

void draw(const std::map<std::string, View>& views, bool tty) {
  std::string out = tty ? "\033[H\033[2J" : "";
  out += "imurt monitor: " + std::to_string(views.size()) + " IMU(s)\n";
  for (const auto& [ns, v] : views) {
    const daemon::DiagLine& d = v.diag;
    const std::uint64_t drops = number(d, "output_dropped") + number(d, "ring_overflows") + number(d, "publish_failed");
    char b[512];
    std::snprintf(b, sizeof b, "%-12s %-5s %s\n  rate %s Hz | samples %s | drops %llu | reconnects %s | %s\n",
                  ns.c_str(), d.level.c_str(), d.message.c_str(), value(d, "rate_hz").c_str(),
                  value(d, "samples").c_str(), static_cast<unsigned long long>(drops), value(d, "reconnects").c_str(),
                  value(d, "calibration_file").c_str());
    out += b;
    if (v.have_sample) {
      std::snprintf(b, sizeof b, "  gyr [%+.5f %+.5f %+.5f] rad/s   acc [%+.4f %+.4f %+.4f] m/s^2\n", v.last.gyr[0],
                    v.last.gyr[1], v.last.gyr[2], v.last.acc[0], v.last.acc[1], v.last.acc[2]);
      out += b;
    }
    out += "  Allan N gyro x " + value(d, "allan_gyro_x_N") + "\n  Allan N accel x " + value(d, "allan_accel_x_N") +
           "\n  covariance " + value(d, "covariance_source") + "\n";
  }
  if (!tty) out += "\n";
  std::fputs(out.c_str(), stdout);
  std::fflush(stdout);
}

void run_monitor(const MonitorOptions& o) {
  daemon::LocalClient client;
  if (const Status s = client.connect(o.socket); !s) fail_command("imurt monitor", s.error().message);
  install_signal_handlers({.ignore_sigpipe = true});
  const bool tty = ::isatty(STDOUT_FILENO) != 0;
  std::map<std::string, View> views;
  std::string line, round_first;  // a round ends when the first IMU of the previous round reports again
  std::uint64_t rounds = 0;
  while (client.read_line(line, &stop_flag())) {
    if (auto s = daemon::parse_imu_line(line)) {
      View& v = views[s->ros_namespace];
      v.last = std::move(*s);
      v.have_sample = true;
    } else if (auto d = daemon::parse_diag_line(line)) {
      if (d->ros_namespace == round_first || round_first.empty()) {
        if (!round_first.empty()) {
          draw(views, tty);
          if (o.rounds > 0 && ++rounds >= o.rounds) return;
        }
        round_first = d->ros_namespace;
      }
      views[d->ros_namespace].diag = std::move(*d);
    }
  }
  if (!views.empty()) draw(views, tty);
}

}  // namespace

void register_monitor(CLI::App& app) {
  auto o = std::make_shared<MonitorOptions>();
  CLI::App* c = app.add_subcommand("monitor", "Terminal view of a running imurtd (its local socket)");
  c->add_option("--socket", o->socket, "imurtd's local socket")->capture_default_str();
  c->add_option("--rounds", o->rounds, "Stop after N refreshes (0: until Ctrl-C or the daemon ends)")
      ->check(integer_in(0, 1'000'000'000, "a refresh count"))
      ->capture_default_str();
  c->callback([o] { run_monitor(*o); });
}

}  // namespace imurt::cli
