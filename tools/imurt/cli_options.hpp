// Pieces the subcommands share word for word: the error exit of a command, the options of a live device
// (`imurt stream`, `record`, `calib capture`) and the CSV output of `stream` and `replay`.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <string>

#include "imurt/core/expected.hpp"

namespace imurt::cli {

/// Prints "COMMAND: error: WHAT" to stderr, then fails the subcommand with exit code 1.
[[noreturn]] void fail_command(const std::string& command, const std::string& what);

/// --port, required unless `required` is false (a command that also takes --can IFACE checks "one of" itself).
void add_port_option(CLI::App& cmd, std::string& port, const std::string& help, bool required = true);
/// --latency-timer MS (0..255, default shown; 0 leaves the adapter's timer alone).
void add_latency_timer_option(CLI::App& cmd, int& ms);
/// --baud and --rate (stream rate, Hz), defaults shown.
void add_baud_rate_options(CLI::App& cmd, std::uint32_t& baud, std::uint32_t& rate,
                           const std::string& rate_help = "Stream rate, Hz");
/// Fails with "--baud N is not an IG1 baud rate" unless the IG1 supports baud.
[[nodiscard]] Status check_ig1_baud(std::uint32_t baud);

/// --csv: the CSV output file, - (the default) for stdout.
void add_csv_option(CLI::App& cmd, std::string& csv);

/// The CSV output: stdout for "-", else a file created by open().
class CsvOutput {
 public:
  CsvOutput() = default;
  CsvOutput(const CsvOutput&) = delete;
  CsvOutput& operator=(const CsvOutput&) = delete;
  ~CsvOutput() { close(); }

  /// Creates path unless it is "-"; false (errno set by fopen) when it cannot be created.
  bool open(const std::string& path);
  [[nodiscard]] std::FILE* file() const noexcept { return out_; }
  [[nodiscard]] bool is_stdout() const noexcept { return out_ == stdout; }
  /// Closes a file, flushes stdout; once.
  void close() noexcept;

 private:
  std::FILE* out_ = stdout;
  bool closed_ = false;
};

}  // namespace imurt::cli
