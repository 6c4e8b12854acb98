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

#include "cli_options.hpp"
#include "commands.hpp"
#include "imurt/allan/analysis.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/pipeline/calib_reload.hpp"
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

void run_stream(const StreamOptions& o) {
  using namespace imurt::pipeline;
  std::string err;
  ImuPipelineConfig cfg;
  const auto mask = parse_mask(o.mask);
  if (!mask) fail(mask.error().message);
  const auto gyro = parse_gyro(o.gyro);
  if (!gyro) fail(gyro.error().message);
  if (!transport::is_supported_baud(o.baud))
    fail("--baud " + std::to_string(o.baud) +
         ": expected one of 9600, 19200, 38400, 57600, 115200, 230400, 256000, 460800, 921600");
  if (o.rate == 0 || o.rate > 1000) fail("--rate " + std::to_string(o.rate) + ": expected 1..1000 Hz");
  cfg.session.format.mask = *mask;
  cfg.session.format.precision32 = o.precision == 32;
  cfg.session.format.radians = true;
  cfg.session.format.gyr_i_rad_scale16 = static_cast<float>(o.gyr_scale16);
  cfg.session.gyro = *gyro;
  cfg.session.stream_rate_hz = o.rate;
  cfg.session.baud = o.baud;
  cfg.rt.priority = o.rt_priority;
  cfg.rt.cpu = o.cpu;
  cfg.driver_cpu = o.cpu;
  cfg.corrector_thread = o.threads == 1 ? CorrectorThread::kDriver : CorrectorThread::kRt;
  cfg.session.read_period_ns = static_cast<Nanoseconds>(o.read_period_ms * 1e6);
  if (o.corrector == "fixed") {
    if (o.precision != 16) fail("--corrector fixed works on the 16-bit wire counts: add --precision 16");
    cfg.corrector = corrector::CorrectorKind::kFixed;
  } else if (o.corrector != "float") {
    fail("--corrector " + o.corrector + ": expected float or fixed");
  }
  // The start-up file passes the same checks as every reload (SIGHUP) later.
  LoadedCalibration initial;
  if (!o.calib.empty()) {
    auto loaded = load_calibration_for(o.calib, cfg.corrector, wire_scales(cfg.session));
    if (!loaded) fail(loaded.error().message);
    initial = std::move(*loaded);
  } else {
    if (const Status fits = check_for_corrector(initial.cal, cfg.corrector, wire_scales(cfg.session)); !fits)
      fail("--corrector " + o.corrector + ": " + fits.error().message);
    initial.loaded_at = calib_file::utc_now_iso8601();
  }
  cfg.calibration = initial.cal;
  CalibrationReloader reloader(std::move(initial), cfg.corrector, wire_scales(cfg.session));
  CsvOutput csv;
  if (!csv.open(o.csv)) fail("cannot create " + o.csv);
  FILE* out = csv.file();
  install_signal_handlers({.reload = true});  // SIGHUP: re-read --calib (without it: say so); never terminates
  FileWatch watch;
  if (o.calib_watch) {
    if (o.calib.empty()) fail("--calib-watch needs --calib FILE");
    if (!watch.open(o.calib, err)) fail(err);
  }
  auto transport = transport::make_serial_transport(o.port, transport::SerialOptions{o.baud, o.latency_timer_ms});
  ImuPipeline p(*transport, cfg);
  const Nanoseconds t0 = monotonic_now();
  const Nanoseconds end = o.duration > 0 ? t0 + static_cast<Nanoseconds>(o.duration * 1e9) : 0;
  if (const Status r = p.start(end); !r) {
    csv.close();
    fail(r.error().message);
  }
  if (!p.realtime_warning().empty()) std::fprintf(stderr, "imurt stream: warning: %s\n", p.realtime_warning().c_str());
  if (!transport->open_note().empty())
    std::fprintf(stderr, "imurt stream: %s: %.*s\n", o.port.c_str(), static_cast<int>(transport->open_note().size()),
                 transport->open_note().data());
  const DeviceIdentity& dev = p.session().device();
  std::fprintf(stderr, "imurt stream: %s: %s, firmware %s, serial %s; mask 0x%X, %d-bit, %u Hz\n", o.port.c_str(),
               dev.model.c_str(), dev.firmware.c_str(), dev.serial.c_str(), *mask, o.precision, o.rate);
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
    const Nanoseconds now = monotonic_now();
    if (live && now - last_report > 500'000'000) {
      const ImuPipelineStats st = p.stats();
      const double rate =
          static_cast<double>(st.session.samples - last_samples) * 1e9 / static_cast<double>(now - last_report);
      last_samples = st.session.samples;
      last_report = now;
      std::fprintf(stderr, "\r%s   ", live_line(st.session, st.output_dropped, rate).c_str());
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
    if (stop_signal_received() || p.finished() || (end > 0 && now >= end)) {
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
  csv.close();
  const ImuPipelineStats st = p.stats();
  const double secs = static_cast<double>(monotonic_now() - t0) / 1e9;
  std::fprintf(stderr, "imurt stream: %llu samples in %.1f s (%.1f Hz)\n",
               static_cast<unsigned long long>(st.session.samples), secs,
               secs > 0 ? static_cast<double>(st.session.samples) / secs : 0.0);
  std::fputs(summary(st.session, &st, "imurt stream:   ").c_str(), stderr);
  std::fprintf(stderr, "imurt stream:   %-26s %llu\nimurt stream:   %-26s %llu\n", "calib reloads ok",
               static_cast<unsigned long long>(reloader.reloads_ok()), "calib reloads rejected",
               static_cast<unsigned long long>(reloader.reloads_rejected()));
  if (!p.error().empty()) fail(p.error());
}
}  // namespace

void register_stream(CLI::App& app) {
  auto o = std::make_shared<StreamOptions>();
  CLI::App* c = app.add_subcommand("stream", "Configure the device and stream corrected samples as EuRoC CSV");
  add_port_option(*c, o->port,
                  "Serial port or pty (e.g. /dev/ttyUSB0, /dev/serial/by-id/..., usb:SERIAL for the adapter with that "
                  "USB serial number, or the simulator's link)");
  add_latency_timer_option(*c, o->latency_timer_ms);
  add_baud_rate_options(*c, o->baud, o->rate, "Stream rate, Hz (SET_STREAM_FREQ)");
  c->add_option("--calib", o->calib,
                "Calibration YAML (identity when absent). SIGHUP re-reads it: a valid file replaces the calibration "
                "in the running loop; an invalid one is rejected with the reason and the last good one stays");
  add_csv_option(*c, o->csv);
  c->add_option("--duration", o->duration, "Stop after S seconds (0: until Ctrl-C)")->capture_default_str();
  c->add_option("--mask", o->mask, "Transmit mask, hex (default acc raw + gyro I raw + temperature)")
      ->capture_default_str();
  c->add_option("--precision", o->precision, "LPBUS data precision: 16 or 32")
      ->check(CLI::IsMember({16, 32}))
      ->capture_default_str();
  c->add_option("--gyro", o->gyro, "Gyroscope feeding the corrector: i, ii or auto")->capture_default_str();
  c->add_option("--gyro-scale16", o->gyr_scale16, "16-bit scale of gyro I in radians mode (100 or 1000)")
      ->capture_default_str();
  c->add_option("--rt-priority", o->rt_priority, "SCHED_FIFO priority of the real-time loop (0: normal scheduling)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  c->add_option("--cpu", o->cpu,
                "Pin the driver thread and the real-time loop to this CPU (-1: no pinning). One core kept for the IMU "
                "makes every driver->RT hand-over a local wake-up (docs/realtime.md)")
      ->capture_default_str();
  c->add_option("--threads", o->threads,
                "2: the corrector runs on its own real-time thread behind the raw ring; 1: on the driver thread, "
                "which then takes --rt-priority and --cpu (one wake-up per sample instead of two: less CPU, lower "
                "latency; docs/realtime.md)")
      ->check(CLI::IsMember({1, 2}))
      ->capture_default_str();
  c->add_option("--read-period", o->read_period_ms,
                "0: wake the driver for every frame (lowest latency). MS > 0: wake every MS ms on average (dithered "
                "+-25 %) and read all frames that arrived: fewer wake-ups, less CPU; samples wait up to MS ms longer "
                "and the mapped timestamps lose ~0.2 ms of accuracy (docs/realtime.md)")
      ->check(CLI::Range(0.0, 100.0))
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
      ->default_str("10");
  c->footer(
      "Signals: SIGINT or SIGTERM end the stream (counters on stderr, exit 0). SIGHUP re-reads the --calib file "
      "(daemon convention) and never ends the process; without --calib it only says there is nothing to reload. "
      "--calib-watch does the same when the file changes.");
  c->callback([o] { run_stream(*o); });
}

}  // namespace imurt::cli
