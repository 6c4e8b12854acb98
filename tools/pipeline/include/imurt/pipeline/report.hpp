// Human-readable reports shared by `imurt stream`, `record` and `replay` (docs/driver.md, CLI).
// Control-thread code (allocates); never on the real-time path.
#pragma once

#include <cstdint>
#include <string>

#include "imurt/can_source/can_source.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/session/session.hpp"

namespace imurt::pipeline {

/// One line: "rate 399.8 Hz | samples 1234 | drops 0 | resyncs 0 | gaps 0 (0 missing) | stalls 0 | reconnects 0".
/// rate_hz < 0 leaves the rate out.
std::string live_line(const session::SessionStats& s, std::uint64_t extra_drops, double rate_hz);
/// Multi-line summary of every declared counter (the session's; with p, the pipeline's and the RT loop's too, and
/// the loop's service-time p99), one "label value" line each, prefixed with prefix (e.g. "imurt stream: ").
std::string summary(const session::SessionStats& s, const PipelineStats* p, const std::string& prefix);
/// The same for a CAN source's counters (its decoder's included).
std::string summary(const can_source::CanSourceCounters& s, const PipelineStats* p, const std::string& prefix);
/// One line for a live CAN stream: "rate 399.8 Hz | samples 1234 | drops 0 | broken cycles 0 | gaps 0 (0 missing)
/// | error frames 0 | reconnects 0".
std::string live_line(const can_source::CanSourceCounters& s, std::uint64_t extra_drops, double rate_hz);

}  // namespace imurt::pipeline
