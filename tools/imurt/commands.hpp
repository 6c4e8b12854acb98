// Each subcommand lives in its own cmd_<name>.cpp and registers itself on the root app.
// A subcommand's callback throws CLI::RuntimeError(code) after printing its error to report failure.
#pragma once

#include <CLI/CLI.hpp>

namespace imurt::cli {

void register_sim(CLI::App& app);              // cmd_sim.cpp
void register_stream(CLI::App& app);           // cmd_stream.cpp
void register_record(CLI::App& app);           // cmd_record.cpp
void register_replay(CLI::App& app);           // cmd_replay.cpp
void register_ports(CLI::App& app);            // cmd_ports.cpp
void register_calib(CLI::App& app);            // cmd_calib.cpp: six-face, multi-pose; calls register_calib_capture
void register_calib_capture(CLI::App& calib);  // cmd_calib_capture.cpp: `imurt calib capture` (guided capture)
void register_allan(CLI::App& app);            // cmd_allan.cpp
void register_echo(CLI::App& app);             // cmd_echo.cpp: imurtd's samples as CSV
void register_monitor(CLI::App& app);          // cmd_monitor.cpp: imurtd's terminal view

}  // namespace imurt::cli
