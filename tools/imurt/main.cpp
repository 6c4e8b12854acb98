// imurt: command-line front end. Thin: every subcommand calls library code.
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"imurt: real-time IMU driver and calibration toolkit for IG1-class IMUs (LPBUS over serial)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "imurt 0.1.0");
  imurt::cli::register_sim(app);
  imurt::cli::register_stream(app);
  imurt::cli::register_record(app);
  imurt::cli::register_replay(app);
  imurt::cli::register_ports(app);
  imurt::cli::register_calib(app);
  imurt::cli::register_allan(app);
  imurt::cli::register_echo(app);
  imurt::cli::register_monitor(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imurt: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
