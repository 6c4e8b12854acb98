// Options and helpers shared by the subcommands (cli_options.hpp).
#include "cli_options.hpp"

#include "flag_checks.hpp"
#include "imurt/calib_file/calib_file.hpp"

namespace imurt::cli {

void fail_command(const std::string& command, const std::string& what) {
  std::fprintf(stderr, "%s: error: %s\n", command.c_str(), what.c_str());
  throw CLI::RuntimeError(1);
}

void add_port_option(CLI::App& cmd, std::string& port, const std::string& help, bool required) {
  CLI::Option* o = cmd.add_option("--port", port, help);
  if (required) o->required();
}

void add_latency_timer_option(CLI::App& cmd, int& ms) {
  cmd.add_option("--latency-timer", ms,
                 "USB-serial (FTDI) latency timer to set at open, ms, 1..255; 0: leave it as it is. Devices without "
                 "one are left alone")
      ->check(integer_in(0, 255, "a latency timer in ms"))
      ->capture_default_str();
}

void add_baud_rate_options(CLI::App& cmd, std::uint32_t& baud, std::uint32_t& rate, const std::string& rate_help) {
  cmd.add_option("--baud", baud, "Baud rate")->check(ig1_baud())->capture_default_str();
  cmd.add_option("--rate", rate, rate_help)->check(integer_in(1, 1000, "a stream rate in Hz"))->capture_default_str();
}

CLI::Validator site_gravity() {
  return number_in(kSiteGravity, [](double g) { return calib_file::site_gravity_hint(g); });
}

CLI::Validator ig1_baud() {
  return integer_one_of({9600, 19200, 38400, 57600, 115200, 230400, 256000, 460800, 921600}, "an IG1 baud rate");
}

void add_csv_option(CLI::App& cmd, std::string& csv) {
  cmd.add_option("--csv", csv, "CSV output file, - for stdout")->capture_default_str();
}

Status CsvOutput::open(const std::string& path, output::Mode mode) {
  auto o = output::OutputFile::open(path, mode);
  if (!o) return fail(o.error());
  out_ = std::move(*o);
  return {};
}

}  // namespace imurt::cli
