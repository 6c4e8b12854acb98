// imurt calib capture: guided calibration capture against a live device or the simulator (docs/formats.md,
// "Guided capture"). Thin: the session is driver/io's, the guidance calib_io's GuidedCapture, the fit calib/methods'.
// One thread: connect, then poll the session; each sample feeds GuidedCapture and is kept for the final fit, the raw
// bytes go to PREFIX.cap through a RecordingTransport.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/capture/capture.hpp"
#include "imurt/guided_capture/guided_capture.hpp"
#include "imurt/methods/multi_pose.hpp"
#include "imurt/methods/six_face.hpp"
#include "imurt/methods/to_calibration_file.hpp"
#include "imurt/session/session.hpp"
#include "imurt/text/format.hpp"
#include "recording.hpp"
#include "signals.hpp"

namespace imurt::cli {

namespace {

struct CaptureOptions {
  std::string port, method, prefix = "calib";
  std::uint32_t baud = 921600;
  std::uint32_t rate = 100;
  double init_static = -1;  // < 0: method default (multi-pose 50 s, six-face 5 s)
  double hold = -1;         // < 0: method default (multi-pose 3 s, six-face 5 s)
  int poses = 40;
  double gravity = 9.80665;
  double max_minutes = 30;
  double k = 4;
  bool no_calibrate = false;
  bool quiet = false;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt calib capture", what);
}

// Samples kept for the final fit, filled on the (only) thread that polls the session.
struct KeepSink final : SampleSink {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> acc, gyr;
  guided_capture::GuidedCapture* guide = nullptr;
  bool changed = false;
  Nanoseconds t0 = -1;
  bool on_sample(const ImuSample& s) noexcept override {
    try {
      if (t0 < 0) t0 = s.sensor_time_ns;
      const Eigen::Vector3d a(s.acc[0], s.acc[1], s.acc[2]);
      t_s.push_back(static_cast<double>(s.sensor_time_ns - t0) * 1e-9);
      acc.push_back(a);
      gyr.emplace_back(s.gyr[0], s.gyr[1], s.gyr[2]);
      if (guide && guide->feed(s.sensor_time_ns, a)) changed = true;
    } catch (...) {  // out of memory: drop the sample (counted by the session as refused)
      return false;
    }
    return true;
  }
};

void print_progress(const guided_capture::GuidedStatus& st, bool tty) {
  if (!tty) return;
  const char* state = st.phase == guided_capture::GuidedPhase::kInitialRest ? "rest"
                      : st.is_static                                        ? "still"
                                                                            : "moving";
  const double frac = st.needed_s > 0 ? std::min(1.0, st.still_s / st.needed_s) : 0.0;
  char bar[21];
  const int filled = static_cast<int>(frac * 20);
  for (int i = 0; i < 20; ++i) bar[i] = i < filled ? '#' : '.';
  bar[20] = 0;
  std::fprintf(stderr, "\r  [%s] %-6s still %5.1f / %4.1f s  done %d/%d  stat %.2g thr %.2g   ", bar, state, st.still_s,
               st.needed_s, st.done, st.target, st.statistic, st.threshold);
  std::fflush(stderr);
}

void run_capture(const CaptureOptions& o) {
  const bool six = o.method == "six-face";
  if (!six && o.method != "multi-pose") fail("--method: expected six-face or multi-pose, got '" + o.method + "'");
  guided_capture::GuidedCaptureOptions g;
  g.method = six ? guided_capture::GuidedMethod::kSixFace : guided_capture::GuidedMethod::kMultiPose;
  g.init_static_s = o.init_static >= 0 ? o.init_static : (six ? 5.0 : 50.0);
  g.hold_s = o.hold >= 0 ? o.hold : (six ? 5.0 : 3.0);
  g.poses = o.poses;
  g.k = o.k;
  // The detector window spans about 1 s (imu_tk's 101 samples at 100 Hz), at least 11 samples.
  g.window = std::max(11, static_cast<int>(o.rate) | 1);
  if (g.hold_s * o.rate < g.window)
    fail("--hold " + std::to_string(g.hold_s) + " s is shorter than the detector window (" + std::to_string(g.window) +
         " samples at " + std::to_string(o.rate) + " Hz)");
  guided_capture::GuidedCapture guide(g);

  const std::string cap_path = o.prefix + ".cap", yaml_path = o.prefix + ".yaml";
  Recording rec("imurt calib capture", cap_path);
  if (const Status s = rec.open(o.port, o.baud); !s) fail(s.error().message);
  session::SessionConfig cfg;
  cfg.stream_rate_hz = o.rate;
  cfg.baud = o.baud;
  cfg.reconnect = false;  // a calibration capture must be one continuous recording
  KeepSink sink;
  sink.guide = &guide;
  const std::size_t expect = static_cast<std::size_t>(o.rate * 60.0 * std::min(o.max_minutes, 60.0));
  sink.t_s.reserve(expect);
  sink.acc.reserve(expect);
  sink.gyr.reserve(expect);
  session::Session session(rec.transport(), cfg, sink);
  if (const Status c = rec.connect(session, o.rate); !c) fail(c.error().message);
  const bool tty = !o.quiet && ::isatty(STDERR_FILENO);
  std::fprintf(stderr, "imurt calib capture: %s: %s, firmware %s, serial %s; capture -> %s\n", o.port.c_str(),
               session.device().model.c_str(), session.device().firmware.c_str(), session.device().serial.c_str(),
               cap_path.c_str());
  std::fprintf(stderr, ">> %s\n", guide.status().instruction.c_str());
  const Nanoseconds start = monotonic_now();
  const Nanoseconds limit = start + static_cast<Nanoseconds>(o.max_minutes * 60e9);
  Nanoseconds last_progress = 0;
  std::string stop_reason;
  bool device_lost = false;
  while (!guide.done()) {
    if (stop_signal_received()) {
      stop_reason = "interrupted";
      break;
    }
    const Nanoseconds now = monotonic_now();
    if (now > limit) {
      stop_reason = "time limit (--max-minutes) reached";
      break;
    }
    if (!session.poll(now + 50'000'000)) {
      device_lost = true;
      stop_reason = "the device stopped sending (hang-up or end of data)";
      break;
    }
    if (sink.changed) {
      sink.changed = false;
      if (tty) std::fputc('\n', stderr);
      for (const auto& e : guide.take_events()) std::fprintf(stderr, "   %s\n", e.c_str());
      std::fprintf(stderr, ">> %s\n", guide.status().instruction.c_str());
    }
    if (now - last_progress > 100'000'000) {
      print_progress(guide.status(), tty);
      last_progress = now;
    }
  }
  if (tty) std::fputc('\n', stderr);
  for (const auto& e : guide.take_events()) std::fprintf(stderr, "   %s\n", e.c_str());
  if (!device_lost) session.request_stop();
  const DeviceIdentity dev = session.device();
  if (const Status s = rec.finish(); !s) fail(s.error().message);
  std::fprintf(stderr, "imurt calib capture: %zu samples (%.1f s), %llu bytes -> %s\n", sink.t_s.size(),
               sink.t_s.empty() ? 0.0 : sink.t_s.back(), static_cast<unsigned long long>(rec.bytes_recorded()),
               cap_path.c_str());
  if (!guide.done()) {
    std::fprintf(stderr, "imurt calib capture: stopped before the protocol was complete (%s): %d of %d %s\n",
                 stop_reason.c_str(), guide.status().done, guide.status().target, six ? "faces" : "poses");
  }
  if (o.no_calibrate) {
    std::fprintf(stderr,
                 "imurt calib capture: --no-calibrate: capture only; calibrate later with imurt calib %s "
                 "--format capture\n",
                 o.method.c_str());
    return;
  }

  methods::FileContext ctx;
  ctx.device = dev;
  ctx.settings = {
      {"source", cap_path}, {"hold_s", text::format("%.10g", g.hold_s)}, {"stream_rate_hz", std::to_string(o.rate)}};
  calib_file::CalibrationFile file;
  if (six) {
    methods::SixFaceOptions so;
    so.gravity = o.gravity;
    so.window = g.window;
    const auto r = methods::calibrate_six_face(sink.acc, so);
    if (!r.status)
      fail("six-face calibration failed: " + r.status.error().message + " (the capture is kept in " + cap_path + ")");
    ctx.settings.emplace_back("init_static_s", text::format("%.10g", g.init_static_s));
    file = methods::to_calibration_file(&r, so, nullptr, {}, ctx);
    std::printf("six-face accelerometer calibration (a = T K (raw - b), raw and output m/s^2):\n");
    for (int i = 0; i < 3; ++i)
      std::printf("  T[%d] = [% .6f % .6f % .6f]   K[%d] = %.6f +- %.1e   b[%d] = % .5f +- %.1e m/s^2\n", i,
                  r.model.T(i, 0), r.model.T(i, 1), r.model.T(i, 2), i, r.model.K(i), r.std.K(i), i, r.model.b(i),
                  r.std.b(i));
    std::printf("  residual rms %.3g m/s^2 over %llu residuals, condition number %.3g\n", r.residuals.rms,
                static_cast<unsigned long long>(r.residuals.count), r.condition_number);
    for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  } else {
    methods::MultiPoseOptions mo;
    mo.gravity = o.gravity;
    mo.init_static_s = g.init_static_s;
    mo.window = g.window;
    const auto r = methods::calibrate_multi_pose(sink.t_s, sink.acc, sink.gyr, mo);
    std::printf("%s", methods::format_report(r, mo).c_str());
    if (!r.status)
      fail("multi-pose calibration failed: " + r.status.error().message + " (the capture is kept in " + cap_path + ")");
    file = methods::to_calibration_file(r, mo, sink.t_s, ctx);
  }
  if (const Status s = calib_file::save_calibration(yaml_path, file); !s) fail(s.error().message);
  std::fprintf(stderr, "imurt calib capture: calibration -> %s\n", yaml_path.c_str());
}

}  // namespace

void register_calib_capture(CLI::App& calib) {
  auto o = std::make_shared<CaptureOptions>();
  CLI::App* c = calib.add_subcommand(
      "capture",
      "Guided calibration capture from a live device or the simulator: tells you what to do, detects "
      "static intervals live, writes PREFIX.cap and the calibration PREFIX.yaml");
  add_port_option(*c, o->port, "Serial port or pty of the device");
  c->add_option("--method", o->method, "six-face | multi-pose")
      ->required()
      ->check(CLI::IsMember({"six-face", "multi-pose"}));
  c->add_option("-o,--output", o->prefix, "Output prefix: PREFIX.cap (capture) and PREFIX.yaml (calibration)")
      ->capture_default_str();
  c->add_option("--init-static", o->init_static, "Initial rest, s (default: multi-pose 50, six-face 5)")
      ->check(number_in(1, 3600, "seconds"));
  c->add_option("--hold", o->hold, "Still time needed per pose/face, s (default: multi-pose 3, six-face 5)")
      ->check(number_in(0.1, 600, "seconds"));
  c->add_option("--poses", o->poses, "Multi-pose: attitudes wanted after the initial rest (36-50 recommended)")
      ->check(integer_in(1, 1000, "a pose count"))
      ->capture_default_str();
  c->add_option("--g", o->gravity, "Local gravity magnitude, m/s^2 (default: standard gravity)")
      ->check(site_gravity())
      ->capture_default_str();
  add_baud_rate_options(*c, o->baud, o->rate);
  c->add_option("--threshold-k", o->k, "Live static threshold, times the initial-rest variance norm")
      ->check(number_in(1, 1000, "a multiple of the rest variance"))
      ->capture_default_str();
  c->add_option("--max-minutes", o->max_minutes, "Stop the capture after this long")
      ->check(number_in(0.1, 1440, "minutes"))
      ->capture_default_str();
  c->add_flag("--no-calibrate", o->no_calibrate, "Write the capture only");
  c->add_flag("--quiet", o->quiet, "No progress line (instructions and events are still printed)");
  c->callback([o] { run_capture(*o); });
}

}  // namespace imurt::cli
