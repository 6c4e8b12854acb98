// Option parsing and reports (report.hpp).
#include "imurt/pipeline/report.hpp"

#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace imurt::pipeline {

std::optional<std::uint32_t> parse_mask(const std::string& text, std::string& error) {
  std::string t = text;
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) t = t.substr(2);
  if (t.empty() || t.size() > 8) {
    error = "transmit mask '" + text + "': expected a hexadecimal bitmask such as 0x10005";
    return std::nullopt;
  }
  for (char c : t) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) {
      error = "transmit mask '" + text + "': '" + std::string(1, c) + "' is not a hexadecimal digit";
      return std::nullopt;
    }
  }
  const auto v = static_cast<std::uint32_t>(std::strtoul(t.c_str(), nullptr, 16));
  if (v == 0 || v >= (1u << lpbus::kOutputCount)) {
    error = "transmit mask '" + text + "': expected a non-empty mask of bits 0-16 (0x1 .. 0x1FFFF)";
    return std::nullopt;
  }
  return v;
}

std::optional<lpbus::GyroSource> parse_gyro(const std::string& text, std::string& error) {
  if (text == "i" || text == "I") return lpbus::GyroSource::kGyrI;
  if (text == "ii" || text == "II") return lpbus::GyroSource::kGyrII;
  if (text == "auto") return lpbus::GyroSource::kAuto;
  error = "--gyro '" + text + "': expected i, ii or auto";
  return std::nullopt;
}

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

std::string summary(const session::SessionStats& s, const PipelineStats* p, const std::string& prefix) {
  std::string out;
  auto line = [&](const std::string& label, std::uint64_t v) {
    char b[128];
    std::snprintf(b, sizeof b, "%-26s %llu\n", label.c_str(), static_cast<unsigned long long>(v));
    out += prefix + b;
  };
  // Each set in its declared order, counters before gauges: a derived figure (the RT loop's p99) goes between them,
  // next to the gauge it belongs with.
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

}  // namespace imurt::pipeline
