// imurt replay: a capture or raw dump through the same session, parser and corrector as `imurt stream`.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "can_options.hpp"
#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/pipeline/can_pipeline.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/pipeline/report.hpp"
#include "imurt/readers/readers.hpp"
#include "imurt/transport/replay.hpp"
#include "input_file.hpp"
#include "options.hpp"
#include "signals.hpp"

namespace imurt::cli {

namespace {
struct ReplayOptions {
  std::string capture, mask, calib, csv = "-", gyro = "auto", angles, format = "capture";
  CanFlags can;
  int precision = 0;
  std::uint32_t rate = 0;
  double gyr_scale16 = 0;
  bool stats = false, pace = false;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt replay", what);
}

// Runs an inline pipeline P over input into EuRoC CSV (path, "-" for stdout); after(p) reads its counters.
template <class P, class Input, class Config, class After>
Status decode_to_csv(Input& input, const Config& cfg, const std::string& path, After&& after) {
  using namespace imurt::pipeline;
  CsvOutput csv;
  if (const Status opened = csv.open(path); !opened) fail(opened.error().message);
  FILE* out = csv.file();
  std::fprintf(out, "%s\n", kEurocCsvHeader);
  install_signal_handlers({.ignore_sigpipe = true});  // a closed pipe is a write error csv.commit() reports
  char line[256];
  P p(input, cfg, [&](const ImuSample& s) {
    const std::size_t n = format_euroc_line(s, line, sizeof line);
    std::fwrite(line, 1, n, out);
    if (stop_signal_received() || csv.failed()) p.request_stop();
  });
  const Status r = p.run();
  after(p);
  if (!r) return r;  // the old output stays (csv's destructor drops the new one)
  return csv.commit();
}

// A candump -L log of an IG1-CAN through the CAN decoder, the same corrector and the same EuRoC CSV writer.
void run_replay_candump(const ReplayOptions& o) {
  using namespace imurt::pipeline;
  if (!o.mask.empty() || o.precision != 0 || !o.angles.empty() || o.gyr_scale16 > 0 || o.gyro != "auto")
    fail(
        "--mask, --precision, --angles, --gyro-scale16 and --gyro are LPBUS settings: a candump log takes "
        "--can-precision, --can-mapping, --can-scales and --gyro-unit");
  const auto can = can_config(o.can, o.rate != 0 ? o.rate : 100);
  if (!can) fail(can.error().message);
  CanPipelineConfig cfg;
  cfg.source.can = *can;
  cfg.source.reconnect = false;
  if (!o.calib.empty()) {
    auto cal = calib_file::load_calibration(o.calib);
    if (!cal) fail(cal.error().message);
    cfg.calibration = *cal;
  }
  can_source::CandumpReplayLink link(o.capture, o.pace);
  can_source::CanSourceCounters st;
  const Status r =
      decode_to_csv<InlineCanPipeline>(link, cfg, o.csv, [&](const InlineCanPipeline& p) { st = p.source().stats(); });
  // Which channels fed acc and gyro, always: the CSV has no room for it.
  std::fprintf(stderr, "imurt replay: %s: candump log, %s\n", o.capture.c_str(), describe(*can).c_str());
  if (o.stats) std::fputs(summary(st, nullptr, "imurt replay:   ").c_str(), stderr);
  if (!r) fail(r.error().message);
  if (st.decoder.samples == 0)
    fail(o.capture + ": no complete cycle of " + describe(*can) + " (" + std::to_string(st.decoder.frames) +
         " frames, " + std::to_string(st.decoder.foreign_node) + " of other nodes, " +
         std::to_string(st.decoder.other_id) + " of other ids): wrong --can-mode, --can-node-id or --can-start-id?");
}

void run_replay(const ReplayOptions& o) {
  using namespace imurt::pipeline;
  if (const Status in_ok = check_input_file(o.capture); !in_ok) fail(in_ok.error().message);
  std::error_code ec;
  if (std::filesystem::is_regular_file(o.capture, ec) && std::filesystem::file_size(o.capture, ec) == 0 && !ec)
    fail(o.capture + ": empty file (0 bytes): nothing to replay");
  if (o.format == "candump") {
    run_replay_candump(o);
    return;
  }
  if (o.format != "capture") fail("--format '" + o.format + "': expected capture (imurt record, raw dumps) or candump");
  transport::ReplayTransport probe(o.capture);
  if (const Status opened = probe.open(); !opened) fail(opened.error().message);
  const bool raw = probe.is_raw_dump();
  const capture::CaptureInfo info = probe.info();
  probe.close();

  ImuPipelineConfig cfg;
  cfg.session.configure = false;
  cfg.session.reconnect = false;
  if (info.format) cfg.session.format = *info.format;
  if (raw && (o.mask.empty() || o.precision == 0))
    fail(o.capture + " is a raw byte dump (no capture header): --mask and --precision are required");
  if (!o.mask.empty()) {
    const auto m = parse_mask(o.mask);
    if (!m) fail(m.error().message);
    cfg.session.format.mask = *m;
  }
  if (o.precision != 0) cfg.session.format.precision32 = o.precision == 32;
  if (!o.angles.empty())
    cfg.session.format.radians = o.angles == "rad";
  else if (raw)
    cfg.session.format.radians = false;  // the device's power-up unit
  if (o.gyr_scale16 > 0) cfg.session.format.gyr_i_rad_scale16 = static_cast<float>(o.gyr_scale16);
  const auto gyro = parse_gyro(o.gyro);
  if (!gyro) fail(gyro.error().message);
  cfg.session.gyro = *gyro;
  if (const Status out = check_csv_outputs(cfg.session.format.mask, cfg.session.gyro); !out)
    fail(o.capture + (o.mask.empty() ? ": " : ": --mask: ") + out.error().message);
  cfg.session.stream_rate_hz = o.rate != 0 ? o.rate : info.stream_rate_hz;
  if (cfg.session.stream_rate_hz == 0) {
    // Neither a flag nor the header: the rate every reader infers (mean step over the first seconds), or an error
    // asking for --rate; never the smallest step, which is one 2 ms count at any rate above 250 Hz.
    readers::ReadOptions ro;
    ro.format = readers::InputFormat::kCapture;
    ro.acc_path = o.capture;
    ro.data_format = cfg.session.format;
    ro.gyro_source = cfg.session.gyro;
    const auto sr = readers::sample_rate(ro);
    if (!sr) fail(sr.error().message);
    cfg.session.stream_rate_hz = static_cast<std::uint32_t>(sr->hz);
  }
  if (!o.calib.empty()) {
    auto cal = calib_file::load_calibration(o.calib);
    if (!cal) fail(cal.error().message);
    cfg.calibration = *cal;
  }
  transport::ReplayTransport t(o.capture, transport::ReplayTransport::Options{o.pace, 921600});
  session::SessionStats st;
  const Status r =
      decode_to_csv<InlineImuPipeline>(t, cfg, o.csv, [&](const InlineImuPipeline& p) { st = p.session().stats(); });
  if (o.stats) {
    std::fprintf(stderr, "imurt replay: %s: %s, mask 0x%X, %d-bit, %s, %u Hz%s%s\n", o.capture.c_str(),
                 raw ? "raw dump" : "capture", cfg.session.format.mask, cfg.session.format.precision32 ? 32 : 16,
                 cfg.session.format.radians ? "radians" : "degrees", cfg.session.stream_rate_hz,
                 info.device.model.empty() ? "" : ", model ", info.device.model.c_str());
    std::fputs(summary(st, nullptr, "imurt replay:   ").c_str(), stderr);
  }
  if (!r) fail(r.error().message);
  if (!t.error().empty()) fail(t.error());
  if (st.decode_errors > 0 && st.samples == 0)
    fail(o.capture + ": no data frame matches mask 0x" +
         [&] {
           char b[16];
           std::snprintf(b, sizeof b, "%X", cfg.session.format.mask);
           return std::string(b);
         }() +
         " / " + std::to_string(cfg.session.format.precision32 ? 32 : 16) + "-bit (" +
         std::to_string(st.decode_errors) + " frames of another size): wrong --mask or --precision?");
}
}  // namespace

void register_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* c = app.add_subcommand("replay", "Decode a capture or raw LPBUS dump into corrected EuRoC CSV");
  c->add_option("capture", o->capture,
                "Capture file (imurt record), raw byte dump, or candump -L log (--format candump)")
      ->required();
  c->add_option("--format", o->format,
                "capture: an imurt capture or raw LPBUS dump; candump: a candump -L log of an IG1-CAN (imurt record "
                "--can, can-utils' candump -L, imurt sim --candump), decoded with the --can-* flags")
      ->capture_default_str();
  add_can_options(*c, o->can);
  c->add_option("--mask", o->mask, "Transmit mask, hex (required for raw dumps; overrides the capture header)")
      ->check(transmit_mask());
  c->add_option("--precision", o->precision, "16 or 32 (required for raw dumps)")
      ->check(integer_one_of({16, 32}, "a data precision in bits"));
  c->add_option("--angles", o->angles, "Angle unit of the data: deg or rad (raw dumps default to deg)")
      ->check(CLI::IsMember({"deg", "rad"}));
  c->add_option("--rate", o->rate,
                "Stream rate for gap detection, Hz (default: from the header, else inferred from the mean sample "
                "step; candump: the cycle rate, default 100)")
      ->check(integer_in(1, 1'000'000, "a rate in Hz"));
  c->add_option("--gyro-scale16", o->gyr_scale16, "16-bit scale of gyro I in radians mode")
      ->check(number_in(1, kMaxGyroScale16, "a 16-bit scale"));
  c->add_option("--gyro", o->gyro, "Gyroscope feeding the corrector: i, ii or auto")->capture_default_str();
  c->add_option("--calib", o->calib, "Calibration YAML (identity when absent)");
  add_csv_option(*c, o->csv);
  c->add_flag("--stats", o->stats, "Print the counters to stderr at the end");
  c->add_flag("--pace", o->pace, "Replay at the recorded pace instead of as fast as possible");
  c->callback([o, c] {
    if (const char* f = given_can_flag(*c); f != nullptr && o->format != "candump")
      fail(std::string(f) + " describes a candump log: add --format candump");
    run_replay(*o);
  });
}

}  // namespace imurt::cli
