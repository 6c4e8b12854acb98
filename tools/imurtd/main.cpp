// imurtd: the daemon that owns the IMUs and publishes them to ROS 2 over DDS (docs/daemon.md). Thin: options,
// signals, the configuration, then imurt::daemon::run.
//   imurtd --config FILE | imurtd --check-config FILE | imurtd --port DEV [--rate HZ] [--calib FILE] [--namespace NS]
//   [--frame-id ID] [--rt-priority P] [--threads 1|2] [--outputs quaternion,mag,temperature]
// Exit: 0 after SIGINT/SIGTERM, or for a valid --check-config; 1 for a bad configuration (the error names the file,
// line and key, or the flag) or when DDS cannot start; nothing is started before the configuration is valid.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "flag_checks.hpp"
#include "imurt/daemon/config.hpp"
#include "imurt/daemon/daemon.hpp"
#include "signals.hpp"

namespace {

int error_exit(const std::string& what) {
  std::fprintf(stderr, "imurtd: error: %s\n", what.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace imurt;
  CLI::App app{"imurtd: IMU daemon publishing calibrated samples and diagnostics to ROS 2 over DDS"};
  app.set_version_flag("--version", "imurtd 0.1.0");
  std::string config, check, socket = "/run/imurt/imurt.sock";
  daemon::ImuConfig one;
  one.key = "command line";
  auto* cfg_opt = app.add_option("--config", config, "YAML configuration (docs/daemon.md)");
  auto* check_opt =
      app.add_option("--check-config", check, "Validate a configuration (calibration files included), exit");
  auto* port_opt = app.add_option("--port", one.port, "One IMU without a file: its serial port or pty");
  app.add_option("--rate", one.rate_hz, "Stream rate, Hz")
      ->check(cli::integer_in(daemon::kRateHz))
      ->capture_default_str();
  app.add_option("--calib", one.calibration, "Calibration YAML (SIGHUP re-reads it)");
  app.add_option("--namespace", one.ros_namespace, "ROS namespace of the topics")->capture_default_str();
  app.add_option("--frame-id", one.frame_id, "header.frame_id")->capture_default_str();
  std::vector<std::string> outputs;
  app.add_option("--outputs", outputs, "One-IMU form: also publish these (quaternion, mag, mag_raw, temperature)")
      ->delimiter(',')
      ->needs(port_opt);
  app.add_option("--socket", socket, "Local socket of the one-IMU form (empty: none)")->capture_default_str();
  app.add_option("--rt-priority", one.rt_priority, "SCHED_FIFO priority of the real-time loop (0: normal)")
      ->check(cli::integer_in(daemon::kRtPriority))
      ->capture_default_str();
  app.add_option("--threads", one.threads, "1: corrector on the driver thread (least CPU), 2: on its own RT thread")
      ->check(cli::integer_one_of({1, 2}, "a thread count"))
      ->capture_default_str();
  cfg_opt->excludes(check_opt)->excludes(port_opt);
  check_opt->excludes(port_opt);
  app.footer(
      "Signals: SIGTERM/SIGINT stop (exit 0); SIGHUP re-reads the --config file and applies each IMU's calibration, "
      "noise and frame_id (other changes need a restart and are named), or with --port the calibration file.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {           // usage: exit 2, as imurt's (docs/errors.md)
    std::string what = cli::validation_text(e);  // a range: "--rate '0': expected ..."
    if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr) {
      for (int i = 1; i < argc; ++i) {  // the first word that is no option of imurtd's, as the user wrote it
        const std::string w = argv[i];
        if (w.size() > 1 && w[0] == '-' && app.get_option_no_throw(w.substr(0, w.find('='))) == nullptr) {
          what = "unknown option " + w;
          break;
        }
      }
    }
    std::fprintf(stderr, "imurtd: error: %s (imurtd --help)\n", what.c_str());
    return 2;
  }
  try {
    Expected<daemon::DaemonConfig> cfg = daemon::DaemonConfig{};
    if (!check.empty() || !config.empty()) {
      cfg = daemon::load_config(check.empty() ? config : check);
    } else if (!one.port.empty()) {
      for (const std::string& o : outputs)
        if (const Status s = daemon::add_output(o, one.outputs); !s)
          return error_exit("command line outputs: " + s.error().message);
      daemon::DaemonConfig c;
      c.source = "command line";
      c.imus.push_back(one);
      c.socket_path = socket;
      if (const Status s = daemon::validate(c); !s) return error_exit(s.error().message);
      cfg = std::move(c);
    } else {
      return error_exit("expected --config FILE, --check-config FILE or --port DEV (see --help)");
    }
    if (!cfg) return error_exit(cfg.error().message);
    if (!check.empty()) {
      std::printf("%s: valid (%zu IMU%s)\n", check.c_str(), cfg->imus.size(), cfg->imus.size() == 1 ? "" : "s");
      return 0;
    }
    cli::install_signal_handlers({.reload = true, .ignore_sigpipe = true});
    daemon::RunHooks hooks{&cli::stop_flag(), [] { return cli::take_reload_request(); }, {}};
    if (!config.empty()) hooks.reload_config = [path = config] { return daemon::load_config(path); };
    if (const Status s = daemon::run(*cfg, hooks); !s) return error_exit(s.error().message);
  } catch (const std::exception& e) {
    return error_exit(e.what());
  }
  return 0;
}
