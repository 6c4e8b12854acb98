// imurt echo: the samples a running imurtd publishes, as CSV, read from its local socket (docs/daemon.md).
#include <cstdio>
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

struct EchoOptions {
  std::string socket = "/run/imurt/imurt.sock";
  std::string ros_namespace;  ///< empty: every IMU
  std::uint64_t count = 0;    ///< 0: until Ctrl-C or the daemon ends
};

void run_echo(const EchoOptions& o) {
  daemon::LocalClient client;
  if (const Status s = client.connect(o.socket); !s) fail_command("imurt echo", s.error().message);
  install_signal_handlers({.ignore_sigpipe = true});
  std::printf(
      "#stamp [ns],namespace,seq,w_x [rad s^-1],w_y [rad s^-1],w_z [rad s^-1],a_x [m s^-2],a_y [m s^-2],"
      "a_z [m s^-2]\n");
  std::string line;
  std::uint64_t n = 0;
  while ((o.count == 0 || n < o.count) && client.read_line(line, &stop_flag())) {
    const auto s = daemon::parse_imu_line(line);
    if (!s || (!o.ros_namespace.empty() && s->ros_namespace != o.ros_namespace)) continue;
    std::printf("%lld,%s,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", static_cast<long long>(s->stamp_ns),
                s->ros_namespace.c_str(), s->seq, s->gyr[0], s->gyr[1], s->gyr[2], s->acc[0], s->acc[1], s->acc[2]);
    ++n;
  }
  std::fflush(stdout);
}

}  // namespace

void register_echo(CLI::App& app) {
  auto o = std::make_shared<EchoOptions>();
  CLI::App* c = app.add_subcommand("echo", "Print the samples a running imurtd publishes, as CSV (its local socket)");
  c->add_option("--socket", o->socket, "imurtd's local socket")->capture_default_str();
  c->add_option("--namespace", o->ros_namespace, "Only this IMU (its ROS namespace)");
  c->add_option("--count", o->count, "Stop after N samples (0: until Ctrl-C or the daemon ends)")
      ->check(integer_in(0, 1'000'000'000'000, "a sample count"))
      ->capture_default_str();
  c->callback([o] { run_echo(*o); });
}

}  // namespace imurt::cli
