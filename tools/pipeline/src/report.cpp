// Reports (report.hpp).
#include "imurt/pipeline/report.hpp"

#include <cstdio>

namespace imurt::pipeline {

namespace {
std::uint64_t resyncs(const lpbus::ParserStats& p) {
  return p.bad_checksum + p.bad_terminator + p.oversize_length;
}
}  // namespace

std::string live_line(const session::SessionStats& s, std::uint64_t extra_drops, double rate_hz) {
  char b[256];
  const std::uint64_t drops = s.ring_overflows + extra_drops;
  if (rate_hz >= 0) {
    std::snprintf(b, sizeof b,
                  "rate %6.1f Hz | samples %llu | drops %llu | resyncs %llu | gaps %llu (%llu missing) | stalls %llu | "
                  "reconnects %llu | %s",
                  rate_hz, static_cast<unsigned long long>(s.samples), static_cast<unsigned long long>(drops),
                  static_cast<unsigned long long>(resyncs(s.parser)), static_cast<unsigned long long>(s.gaps),
                  static_cast<unsigned long long>(s.samples_missing), static_cast<unsigned long long>(s.stalls),
                  static_cast<unsigned long long>(s.reconnects), session::to_string(s.state));
  } else {
    std::snprintf(b, sizeof b, "samples %llu | drops %llu | resyncs %llu | gaps %llu (%llu missing)",
                  static_cast<unsigned long long>(s.samples), static_cast<unsigned long long>(drops),
                  static_cast<unsigned long long>(resyncs(s.parser)), static_cast<unsigned long long>(s.gaps),
                  static_cast<unsigned long long>(s.samples_missing));
  }
  return b;
}

namespace {
// Every set in its declared order, counters before gauges: a derived figure (the RT loop's p99) goes between them,
// next to the gauge it belongs with.
template <class Source>
std::string summary_of(const Source& s, const PipelineStats* p, const std::string& prefix) {
  std::string out;
  auto line = [&](const std::string& label, std::uint64_t v) {
    char b[128];
    std::snprintf(b, sizeof b, "%-26s %llu\n", label.c_str(), static_cast<unsigned long long>(v));
    out += prefix + b;
  };
  auto lines = [&](const auto& set, CounterKind kind) {
    for_each_counter(set, [&](const CounterInfo& c, std::uint64_t v) {
      if (c.kind == kind) line(counter_label(c), v);
    });
  };
  lines(s, CounterKind::kCounter);
  lines(s, CounterKind::kGauge);
  if (p) {
    const PipelineCounters& own = *p;
    lines(own, CounterKind::kCounter);
    lines(own, CounterKind::kGauge);
    lines(p->rt, CounterKind::kCounter);
    line("rt service p99 (ns, <=)", p->rt.service_quantile_ns(0.99));
    lines(p->rt, CounterKind::kGauge);
  }
  return out;
}
}  // namespace

std::string summary(const session::SessionStats& s, const PipelineStats* p, const std::string& prefix) {
  return summary_of(s, p, prefix);
}

std::string summary(const can_source::CanSourceCounters& s, const PipelineStats* p, const std::string& prefix) {
  return summary_of(s, p, prefix);
}

std::string live_line(const can_source::CanSourceCounters& s, std::uint64_t extra_drops, double rate_hz) {
  char b[256];
  const std::uint64_t drops = s.ring_overflows + extra_drops;
  const can::DecoderCounters& d = s.decoder;
  std::snprintf(b, sizeof b,
                "rate %6.1f Hz | samples %llu | drops %llu | broken cycles %llu | gaps %llu (%llu missing) | "
                "error frames %llu | reconnects %llu",
                rate_hz, static_cast<unsigned long long>(d.samples), static_cast<unsigned long long>(drops),
                static_cast<unsigned long long>(d.incomplete_cycles) + static_cast<unsigned long long>(d.non_finite),
                static_cast<unsigned long long>(d.gaps), static_cast<unsigned long long>(d.samples_missing),
                static_cast<unsigned long long>(d.error_frames), static_cast<unsigned long long>(s.reconnects));
  return b;
}

}  // namespace imurt::pipeline
