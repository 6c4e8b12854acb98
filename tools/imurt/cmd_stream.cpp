// imurt stream: configure the device, stream corrected samples as EuRoC CSV (docs/driver.md).
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "can_options.hpp"
#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/allan/analysis.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/pipeline/calib_reload.hpp"
#include "imurt/pipeline/can_pipeline.hpp"
#include "imurt/pipeline/online_allan.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/pipeline/report.hpp"
#include "imurt/transport/transport.hpp"
#include "options.hpp"
#include "signals.hpp"

namespace imurt::cli {

namespace {
struct StreamOptions {
  std::string port;
  std::string can_iface;  ///< --can IFACE: an IG1-CAN on SocketCAN instead of --port
  CanFlags can;
  bool set_can_output = false;  ///< --port with --set-can-output: write the --can-* settings to the device
  std::uint32_t can_heartbeat = 1, can_bitrate = 500;
  std::uint32_t baud = 921600;
  int latency_timer_ms = 1;  ///< --latency-timer
  std::uint32_t rate = 100;
  std::string calib;
  std::string csv = "-";
  double duration = 0;
  std::string mask = "0x10005";
  int precision = 32;
  std::string gyro = "auto";
  int rt_priority = 80;
  int cpu = -1;               ///< pin the driver and RT threads to this CPU; -1: no pinning
  int threads = 2;            ///< 2: corrector on its own RT thread; 1: on the driver thread
  double read_period_ms = 0;  ///< > 0: periodic reads (one wake-up per period instead of per frame)
  double gyr_scale16 = 100;
  std::string corrector = "float";
  double allan_every = 0;    ///< s between live Allan estimates on stderr; 0: off
  bool calib_watch = false;  ///< reload --calib when it is written or replaced (inotify), as on SIGHUP
};

// Watches one file through its directory (inotify): editors and save_calibration() replace a file by renaming a
// temporary over it, which a watch on the file itself would miss after the first time. A change is a close after
// writing (IN_CLOSE_WRITE) or a rename onto the name (IN_MOVED_TO); a queue overflow counts as a change.
class FileWatch {
 public:
  FileWatch() = default;
  FileWatch(const FileWatch&) = delete;
  FileWatch& operator=(const FileWatch&) = delete;
  ~FileWatch() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool open(const std::string& path, std::string& err) {
    const std::filesystem::path p(path);
    name_ = p.filename().string();
    const std::string dir = p.parent_path().empty() ? "." : p.parent_path().string();
    fd_ = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (fd_ < 0 || ::inotify_add_watch(fd_, dir.c_str(), IN_CLOSE_WRITE | IN_MOVED_TO) < 0) {
      err = "--calib-watch: cannot watch " + dir + ": " + std::strerror(errno);
      return false;
    }
    return true;
  }
  /// Non-blocking: true if the file changed since the last call (any number of events coalesce).
  bool changed() {
    if (fd_ < 0) return false;
    bool hit = false;
    alignas(inotify_event) char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;  // EAGAIN: drained
      for (ssize_t off = 0; off < n;) {
        const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
        if ((ev->mask & IN_Q_OVERFLOW) != 0 || (ev->len > 0 && name_ == ev->name)) hit = true;
        off += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
      }
    }
    return hit;
  }

 private:
  int fd_ = -1;
  std::string name_;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt stream", what);
}

std::uint64_t samples_of(const pipeline::ImuPipelineStats& st) {
  return st.session.samples;
}
std::uint64_t samples_of(const pipeline::CanPipelineStats& st) {
  return st.source.decoder.samples;
}
std::string live_of(const pipeline::ImuPipelineStats& st, double rate) {
  return pipeline::live_line(st.session, st.output_dropped, rate);
}
std::string live_of(const pipeline::CanPipelineStats& st, double rate) {
  return pipeline::live_line(st.source, st.output_dropped, rate);
}
std::string summary_of(const pipeline::ImuPipelineStats& st) {
  return pipeline::summary(st.session, &st, "imurt stream:   ");
}
std::string summary_of(const pipeline::CanPipelineStats& st) {
  return pipeline::summary(st.source, &st, "imurt stream:   ");
}

// The consumer loop of either pipeline: CSV rows, live line, Allan estimates, calibration reloads, the end.
template <class P>
void consume(P& p, const StreamOptions& o, CsvOutput& csv, pipeline::CalibrationReloader& reloader, FileWatch& watch,
             Nanoseconds t0, Nanoseconds end) {
  using namespace imurt::pipeline;
  FILE* out = csv.file();
  std::fprintf(out, "%s\n", kEurocCsvHeader);
  // Live Allan statistics: this (normal-priority) consumer thread forwards every corrected sample into the
  // accumulator's own ring; the accumulator runs on its own background thread (calib/allan/online.hpp).
  std::unique_ptr<imurt::ring::SpscRing<ImuSample>> allan_ring;
  imurt::ring::Doorbell allan_bell;
  std::unique_ptr<pipeline::OnlineAllanThread> allan;
  if (o.allan_every > 0) {
    allan_ring = std::make_unique<imurt::ring::SpscRing<ImuSample>>(16384);
    allan = std::make_unique<pipeline::OnlineAllanThread>(*allan_ring, allan_bell);
    allan->start();
  }
  Nanoseconds last_allan = t0;
  Nanoseconds last_watch = t0;
  const bool live = ::isatty(STDERR_FILENO) != 0;
  Nanoseconds last_report = t0;
  std::uint64_t last_samples = 0;
  char line[256];
  ImuSample s;
  bool stopping = false;
  for (;;) {
    const std::uint32_t seen = p.output_bell().epoch();
    bool any = false;
    while (p.output().try_pop(s)) {
      any = true;
      const std::size_t n = format_euroc_line(s, line, sizeof line);
      std::fwrite(line, 1, n, out);
      if (allan) (void)allan_ring->try_push(s);  // a full ring counts the drop; acquisition never waits
    }
    if (any && allan) allan_bell.ring();
    if (any && csv.is_stdout()) std::fflush(out);
    const bool write_failed = any && csv.failed();  // a full disk, a closed pipe: stop, commit() says why
    const Nanoseconds now = monotonic_now();
    if (live && now - last_report > 500'000'000) {
      const auto st = p.stats();
      const double rate =
          static_cast<double>(samples_of(st) - last_samples) * 1e9 / static_cast<double>(now - last_report);
      last_samples = samples_of(st);
      last_report = now;
      std::fprintf(stderr, "\r%s   ", live_of(st, rate).c_str());
    }
    if (allan && now - last_allan >= static_cast<Nanoseconds>(o.allan_every * 1e9)) {
      last_allan = now;
      const allan::AllanResult est = allan->estimate(o.rate);
      std::fprintf(stderr, "%simurt stream: live Allan estimate after %llu samples (%llu dropped by its ring):\n%s",
                   live ? "\n" : "", static_cast<unsigned long long>(allan->consumed()),
                   static_cast<unsigned long long>(allan_ring->dropped()), allan::summary_text(est).c_str());
    }
    // SIGHUP, or (--calib-watch) the file was written or replaced, looked at every 100 ms at most.
    bool reload = take_reload_request();
    const char* why = "SIGHUP";
    if (o.calib_watch && now - last_watch >= 100'000'000) {
      last_watch = now;
      if (watch.changed()) {
        reload = true;
        why = "file changed";
      }
    }
    if (!stopping && reload) {
      // Off the RT thread: read and validate here, publish only a good calibration (lock-free swap in the loop).
      const ReloadResult rr = reloader.reload();
      // Rows already formatted go to disk first: the CSV is flushed at every reload, so a reader can tell which
      // rows were written before it.
      std::fflush(out);
      if (rr.status == ReloadStatus::kReloaded) {
        p.publish_calibration(reloader.current().cal);
        std::fprintf(stderr, "%simurt stream: %s (%s)\n", live ? "\n" : "", rr.message.c_str(), why);
      } else if (rr.status == ReloadStatus::kRejected) {
        std::fprintf(stderr, "%simurt stream: error: %s (%s)\n", live ? "\n" : "", rr.message.c_str(), why);
      } else {
        std::fprintf(stderr, "%simurt stream: SIGHUP: %s (start with --calib FILE to reload one)\n", live ? "\n" : "",
                     rr.message.c_str());
      }
      std::fflush(stderr);
    }
    if (stopping) break;
    if (stop_signal_received() || p.finished() || (end > 0 && now >= end) || write_failed) {
      p.stop();  // joins the driver and drains the RT loop; one more pass empties the output ring
      stopping = true;
      continue;
    }
    if (!any) p.output_bell().wait_for(seen, std::chrono::milliseconds(50));
  }
  if (live) std::fprintf(stderr, "\n");
  if (allan) {
    allan->stop();
    std::fprintf(stderr, "imurt stream: final Allan estimate over %llu samples:\n%s",
                 static_cast<unsigned long long>(allan->consumed()),
                 allan::summary_text(allan->estimate(o.rate)).c_str());
  }
  // Closed (write errors reported) even if the stream ended in an error: what was streamed is a measurement record.
  const Status written = csv.commit();
  const auto st = p.stats();
  const double secs = static_cast<double>(monotonic_now() - t0) / 1e9;
  std::fprintf(stderr, "imurt stream: %llu samples in %.1f s (%.1f Hz)\n",
               static_cast<unsigned long long>(samples_of(st)), secs,
               secs > 0 ? static_cast<double>(samples_of(st)) / secs : 0.0);
  std::fputs(summary_of(st).c_str(), stderr);
  std::fprintf(stderr, "imurt stream:   %-26s %llu\nimurt stream:   %-26s %llu\n", "calib reloads ok",
               static_cast<unsigned long long>(reloader.reloads_ok()), "calib reloads rejected",
               static_cast<unsigned long long>(reloader.reloads_rejected()));
  if (!written) fail(written.error().message);
  if (!p.error().empty()) fail(p.error());
}

// The signal handlers and the --calib-watch watch of either pipeline (the CSV opens once the stream has started).
void open_outputs(const StreamOptions& o, CsvOutput&, FileWatch& watch) {
  // SIGHUP: re-read --calib (without it: say so); never terminates. A closed pipe: a write error, reported.
  install_signal_handlers({.reload = true, .ignore_sigpipe = true});
  if (o.calib_watch) {
    if (o.calib.empty()) fail("--calib-watch needs --calib FILE");
    std::string err;
    if (!watch.open(o.calib, err)) fail(err);
  }
}

// Starts either pipeline, prints its warning and the banner (banner(p): after start, when the device is known), then
// runs the consumer loop.
template <class P, class Banner>
void start_and_consume(P& p, const StreamOptions& o, CsvOutput& csv, pipeline::CalibrationReloader& reloader,
                       FileWatch& watch, Banner&& banner) {
  const Nanoseconds t0 = monotonic_now();
  const Nanoseconds end = o.duration > 0 ? t0 + static_cast<Nanoseconds>(o.duration * 1e9) : 0;
  if (const Status r = p.start(end); !r) fail(r.error().message);  // nothing streamed: an existing CSV stays
  // A live output (followable while it grows, kept under its name by a crash), created only now that the device
  // streams.
  if (const Status opened = csv.open(o.csv, output::Mode::kLive); !opened) {
    p.stop();
    fail(opened.error().message);
  }
  if (!p.realtime_warning().empty()) std::fprintf(stderr, "imurt stream: warning: %s\n", p.realtime_warning().c_str());
  std::fprintf(stderr, "imurt stream: %s\n", banner(p).c_str());
  consume(p, o, csv, reloader, watch, t0, end);
}

// Calibration at start-up (the same checks as every reload later), then the reloader.
pipeline::CalibrationReloader make_reloader(const StreamOptions& o, corrector::CorrectorKind kind,
                                            const corrector::WireScales& scales, corrector::ImuCalibration& cal) {
  using namespace imurt::pipeline;
  LoadedCalibration initial;
  if (!o.calib.empty()) {
    auto loaded = load_calibration_for(o.calib, kind, scales);
    if (!loaded) fail(loaded.error().message);
    initial = std::move(*loaded);
  } else {
    if (const Status fits = check_for_corrector(initial.cal, kind, scales); !fits)
      fail("--corrector " + o.corrector + ": " + fits.error().message);
    initial.loaded_at = calib_file::utc_now_iso8601();
  }
  cal = initial.cal;
  return CalibrationReloader(std::move(initial), kind, scales);
}

// An IG1-CAN on a SocketCAN interface: the CAN source (reconnecting) in the same pipeline and consumer loop.
void run_stream_can(const StreamOptions& o, pipeline::CanPipelineConfig cfg) {
  using namespace imurt::pipeline;
  const auto can = can_config(o.can, o.rate);
  if (!can) fail(can.error().message);
  cfg.source.can = *can;
  if (cfg.corrector == corrector::CorrectorKind::kFixed && can->precision != can::Precision::k16)
    fail("--corrector fixed works on the 16-bit wire counts: add --can-precision 16");
  CalibrationReloader reloader = make_reloader(o, cfg.corrector, wire_scales(*can), cfg.calibration);
  CsvOutput csv;
  FileWatch watch;
  open_outputs(o, csv, watch);
  can_source::SocketCanLink link(o.can_iface, can_source::SocketCanOptions{can_source::node_ids(*can), true, 0});
  CanPipeline p(link, cfg);
  start_and_consume(p, o, csv, reloader, watch, [&](CanPipeline&) { return o.can_iface + ": " + describe(*can); });
}

void run_stream(const StreamOptions& o) {
  using namespace imurt::pipeline;
  if (o.port.empty() == o.can_iface.empty()) fail("give exactly one of --port PORT (LPBUS) or --can IFACE (IG1-CAN)");
  PipelineConfig common;
  common.rt.priority = o.rt_priority;
  common.rt.cpu = o.cpu;
  common.driver_cpu = o.cpu;
  common.corrector_thread = o.threads == 1 ? CorrectorThread::kDriver : CorrectorThread::kRt;
  corrector::CorrectorKind kind = corrector::CorrectorKind::kFloat;
  if (o.corrector == "fixed") {
    kind = corrector::CorrectorKind::kFixed;
  } else if (o.corrector != "float") {
    fail("--corrector " + o.corrector + ": expected float or fixed");
  }
  if (!o.can_iface.empty()) {
    CanPipelineConfig cfg;
    static_cast<PipelineConfig&>(cfg) = common;
    cfg.corrector = kind;
    run_stream_can(o, cfg);
    return;
  }
  ImuPipelineConfig cfg;
  static_cast<PipelineConfig&>(cfg) = common;
  cfg.corrector = kind;
  const auto mask = parse_mask(o.mask);
  if (!mask) fail(mask.error().message);
  const auto gyro = parse_gyro(o.gyro);
  if (!gyro) fail(gyro.error().message);
  if (const Status out = check_csv_outputs(*mask, *gyro); !out) fail("--mask " + o.mask + ": " + out.error().message);
  cfg.session.format.mask = *mask;
  cfg.session.format.precision32 = o.precision == 32;
  cfg.session.format.radians = true;
  cfg.session.format.gyr_i_rad_scale16 = static_cast<float>(o.gyr_scale16);
  cfg.session.gyro = *gyro;
  cfg.session.stream_rate_hz = o.rate;
  cfg.session.baud = o.baud;
  cfg.session.read_period_ns = static_cast<Nanoseconds>(o.read_period_ms * 1e6);
  if (kind == corrector::CorrectorKind::kFixed && o.precision != 16)
    fail("--corrector fixed works on the 16-bit wire counts: add --precision 16");
  if (o.set_can_output) {
    const auto can = can_config(o.can, o.rate);
    if (!can) fail(can.error().message);
    session::CanOutputSettings out;
    out.mode = static_cast<std::uint32_t>(can->mode);
    out.start_id = can->start_id;
    out.precision = static_cast<std::uint32_t>(can->precision);
    out.baud_kbps = o.can_bitrate;
    out.heartbeat = o.can_heartbeat;
    for (std::size_t i = 0; i < out.mapping.size(); ++i) out.mapping[i] = can->mapping[i];
    out.node_id = can->node_id;
    cfg.session.can_output = out;
  }
  CalibrationReloader reloader = make_reloader(o, cfg.corrector, wire_scales(cfg.session), cfg.calibration);
  CsvOutput csv;
  FileWatch watch;
  open_outputs(o, csv, watch);
  auto transport = transport::make_serial_transport(o.port, transport::SerialOptions{o.baud, o.latency_timer_ms});
  ImuPipeline p(*transport, cfg);
  start_and_consume(p, o, csv, reloader, watch, [&](ImuPipeline& started) {
    if (!transport->open_note().empty())  // e.g. the FTDI latency timer set at open
      std::fprintf(stderr, "imurt stream: %s: %.*s\n", o.port.c_str(), static_cast<int>(transport->open_note().size()),
                   transport->open_note().data());
    const DeviceIdentity& dev = started.session().device();
    char b[512];
    std::snprintf(b, sizeof b, "%s: %s, firmware %s, serial %s; mask 0x%X, %d-bit, %u Hz", o.port.c_str(),
                  dev.model.c_str(), dev.firmware.c_str(), dev.serial.c_str(), *mask, o.precision, o.rate);
    return std::string(b);
  });
}
}  // namespace

void register_stream(CLI::App& app) {
  auto o = std::make_shared<StreamOptions>();
  CLI::App* c = app.add_subcommand("stream", "Configure the device and stream corrected samples as EuRoC CSV");
  add_port_option(*c, o->port,
                  "Serial port or pty (e.g. /dev/ttyUSB0, /dev/serial/by-id/..., usb:SERIAL for the adapter with that "
                  "USB serial number, or the simulator's link)",
                  false);
  add_latency_timer_option(*c, o->latency_timer_ms);
  c->add_option("--can", o->can_iface,
                "IG1-CAN on this SocketCAN interface (e.g. can0, vcan0) instead of --port: the device is configured "
                "over its serial port beforehand; --can-* say what it sends (docs/can.md)");
  add_can_options(*c, o->can);
  c->add_flag("--set-can-output", o->set_can_output,
              "With --port: also write the --can-* settings, --can-heartbeat and --can-bitrate into the device's CAN "
              "output registers during the handshake (LPBUS 110-121; the node id is the device's IMU id, checked)");
  c->add_option("--can-heartbeat", o->can_heartbeat, "With --set-can-output: heartbeat code 0, 1, 2, 5, 10")
      ->check(can_heartbeat_code())
      ->capture_default_str();
  c->add_option("--can-bitrate", o->can_bitrate, "With --set-can-output: CAN bit rate, kbit/s")
      ->check(integer_one_of({125, 250, 500, 800, 1000}, "a CAN bit rate in kbit/s"))
      ->capture_default_str();
  add_baud_rate_options(*c, o->baud, o->rate, "Stream rate, Hz (SET_STREAM_FREQ)");
  c->add_option("--calib", o->calib,
                "Calibration YAML (identity when absent). SIGHUP re-reads it: a valid file replaces the calibration "
                "in the running loop; an invalid one is rejected with the reason and the last good one stays");
  add_csv_option(*c, o->csv);
  c->add_option("--duration", o->duration, "Stop after S seconds (0: until Ctrl-C)")
      ->check(number_in(0, kMaxDurationS, "seconds"))
      ->capture_default_str();
  c->add_option("--mask", o->mask, "Transmit mask, hex (default acc raw + gyro I raw + temperature)")
      ->check(transmit_mask())
      ->capture_default_str();
  c->add_option("--precision", o->precision, "LPBUS data precision: 16 or 32")
      ->check(integer_one_of({16, 32}, "a data precision in bits"))
      ->capture_default_str();
  c->add_option("--gyro", o->gyro, "Gyroscope feeding the corrector: i, ii or auto")->capture_default_str();
  c->add_option("--gyro-scale16", o->gyr_scale16, "16-bit scale of gyro I in radians mode (100 or 1000)")
      ->check(number_in(1, kMaxGyroScale16, "a 16-bit scale"))
      ->capture_default_str();
  c->add_option("--rt-priority", o->rt_priority, "SCHED_FIFO priority of the real-time loop (0: normal scheduling)")
      ->check(integer_in(0, 99, "a SCHED_FIFO priority"))
      ->capture_default_str();
  c->add_option("--cpu", o->cpu,
                "Pin the driver thread and the real-time loop to this CPU (-1: no pinning). One core kept for the IMU "
                "makes every driver->RT hand-over a local wake-up (docs/realtime.md)")
      ->check(integer_in(-1, kMaxCpu, "a CPU number (-1: none)"))
      ->capture_default_str();
  c->add_option("--threads", o->threads,
                "2: the corrector runs on its own real-time thread behind the raw ring; 1: on the driver thread, "
                "which then takes --rt-priority and --cpu (one wake-up per sample instead of two: less CPU, lower "
                "latency; docs/realtime.md)")
      ->check(integer_one_of({1, 2}, "a thread count"))
      ->capture_default_str();
  c->add_option("--read-period", o->read_period_ms,
                "0: wake the driver for every frame (lowest latency). MS > 0: wake every MS ms on average (dithered "
                "+-25 %) and read all frames that arrived: fewer wake-ups, less CPU; samples wait up to MS ms longer "
                "and the mapped timestamps lose ~0.2 ms of accuracy (docs/realtime.md)")
      ->check(number_in(0, 100, "a read period in ms"))
      ->capture_default_str();
  c->add_option("--corrector", o->corrector, "Corrector in the real-time loop: float, or fixed (needs --precision 16)")
      ->check(CLI::IsMember({"float", "fixed"}))
      ->capture_default_str();
  c->add_flag("--calib-watch", o->calib_watch,
              "Also reload --calib whenever the file is written or replaced (inotify on its directory), with the "
              "same checks as SIGHUP");
  c->add_option("--allan", o->allan_every,
                "Accumulate Allan statistics on a background thread and print live estimates every S seconds")
      ->expected(0, 1)
      ->default_str("10")
      ->check(number_in(0.1, 1e6, "seconds between estimates"));
  c->footer(
      "Signals: SIGINT or SIGTERM end the stream (counters on stderr, exit 0). SIGHUP re-reads the --calib file "
      "(daemon convention) and never ends the process; without --calib it only says there is nothing to reload. "
      "--calib-watch does the same when the file changes.");
  c->callback([o, c] {
    // Flags of one link given with the other are refused, not ignored.
    if (!o->can_iface.empty()) {
      for (const char* serial : {"--baud", "--mask", "--precision", "--gyro", "--gyro-scale16", "--read-period"}) {
        if (c->count(serial) > 0)
          fail(std::string(serial) + " is an LPBUS setting: it does not apply to --can " + o->can_iface);
      }
      for (const char* port_only : {"--set-can-output", "--can-heartbeat", "--can-bitrate"}) {
        if (c->count(port_only) > 0)
          fail(std::string(port_only) + " configures the device over --port: it does not apply to --can " +
               o->can_iface);
      }
    }
    if (!o->port.empty() && !o->set_can_output) {
      for (const char* can : {"--can-mode", "--can-node-id", "--can-start-id", "--can-precision", "--can-mapping",
                              "--can-scales", "--gyro-unit", "--can-heartbeat", "--can-bitrate"}) {
        if (c->count(can) > 0) fail(std::string(can) + " with --port needs --set-can-output (or use --can IFACE)");
      }
    }
    run_stream(*o);
  });
}

}  // namespace imurt::cli
