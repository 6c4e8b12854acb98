// Pieces the subcommands share word for word: the error exit of a command, the options of a live device
// (`imurt stream`, `record`, `calib capture`) and the CSV output of `stream` and `replay`.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <string>

#include "imurt/core/expected.hpp"
#include "imurt/output/output_file.hpp"

namespace imurt::cli {

/// Prints "COMMAND: error: WHAT" to stderr, then fails the subcommand with exit code 1.
[[noreturn]] void fail_command(const std::string& command, const std::string& what);

/// --port, required unless `required` is false (a command that also takes --can IFACE checks "one of" itself).
void add_port_option(CLI::App& cmd, std::string& port, const std::string& help, bool required = true);
/// --latency-timer MS (0..255, default shown; 0 leaves the adapter's timer alone).
void add_latency_timer_option(CLI::App& cmd, int& ms);
/// --baud (one of the IG1's baud rates) and --rate (stream rate, 1..1000 Hz), defaults shown, checked at parse time.
void add_baud_rate_options(CLI::App& cmd, std::uint32_t& baud, std::uint32_t& rate,
                           const std::string& rate_help = "Stream rate, Hz");
/// The IG1's baud rates (transport::is_supported_baud), as a --baud check.
[[nodiscard]] CLI::Validator ig1_baud();
/// --g: number_in(kSiteGravity), the refusal followed by the likely unit ("--g '1': expected a site gravity in m/s^2
/// in [9.76, 9.84]: that is 1 g; give m/s^2 (e.g. 9.81)").
[[nodiscard]] CLI::Validator site_gravity();

/// --csv: the CSV output file, - (the default) for stdout.
void add_csv_option(CLI::App& cmd, std::string& csv);

/// The CSV output of `stream` and `replay`: stdout for "-", else an output::OutputFile (an existing file is
/// replaced only by commit(); a device or FIFO is written in place; every write error is reported).
class CsvOutput {
 public:
  /// The error names the path and why (missing folder, permission, a directory).
  [[nodiscard]] Status open(const std::string& path, output::Mode mode = output::Mode::kReplace);
  [[nodiscard]] std::FILE* file() const noexcept { return out_.file(); }
  [[nodiscard]] bool is_stdout() const noexcept { return out_.path() == "-"; }
  /// Whether a write has failed already (the command should stop: commit() reports it).
  [[nodiscard]] bool failed() const noexcept { return out_.file() != nullptr && std::ferror(out_.file()) != 0; }
  /// Flushes, closes and replaces the file; "x.csv: write failed: No space left on device".
  [[nodiscard]] Status commit() { return out_.commit(); }
  /// Drops the new output: an existing file stays as it was.
  void abandon() noexcept { out_.abandon(); }

 private:
  output::OutputFile out_;
};

}  // namespace imurt::cli
