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

std::string summary(const session::SessionStats& s, const PipelineStats* p, const std::string& prefix) {
  std::string out;
  auto line = [&](const char* name, std::uint64_t v) {
    char b[128];
    std::snprintf(b, sizeof b, "%-26s %llu\n", name, static_cast<unsigned long long>(v));
    out += prefix + b;
  };
  line("samples", s.samples);
  line("frames ok", s.parser.frames_ok);
  line("bad checksum", s.parser.bad_checksum);
  line("bad terminator", s.parser.bad_terminator);
  line("oversize length", s.parser.oversize_length);
  line("bytes skipped", s.parser.bytes_skipped);
  line("bytes read", s.bytes_read);
  line("decode errors", s.decode_errors);
  line("other frames", s.other_frames);
  line("gaps", s.gaps);
  line("samples missing", s.samples_missing);
  line("sensor resets", s.sensor_resets);
  line("stalls", s.stalls);
  line("hang-ups", s.hangups);
  line("reconnects", s.reconnects);
  line("open failures", s.open_failures);
  line("ack timeouts", s.ack_timeouts);
  line("retries", s.retries);
  line("nacks", s.nacks);
  line("io errors", s.io_errors);
  line("raw ring overflows", s.ring_overflows);
  if (p) {
    line("output ring overflows", p->output_dropped);
    line("rt loop processed", p->rt.processed);
    line("rt service p99 (ns, <=)", p->rt.service_quantile_ns(0.99));
    line("rt service max (ns)", p->rt.max_service_ns);
  }
  return out;
}

}  // namespace imurt::pipeline
