// imurt calib: six-face (accelerometer six-position, gyro rate table) and multi-pose (imu_tk method) calibration of
// a recording; `imurt calib capture` (guided capture) is registered by cmd_calib_capture.cpp.
// Logic: imurt::methods (calib/methods); docs/calibration.md.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/calib_file/calib_file.hpp"
#include "imurt/methods/multi_pose.hpp"
#include "imurt/methods/six_face.hpp"
#include "imurt/methods/static_plot.hpp"
#include "imurt/methods/to_calibration_file.hpp"
#include "imurt/readers/readers.hpp"
#include "imurt/text/format.hpp"
#include "input_file.hpp"
#include "options.hpp"

namespace imurt::cli {
namespace {

namespace cm = imurt::methods;

[[noreturn]] void fail(const char* cmd, const std::string& what) {
  fail_command(std::string("imurt calib ") + cmd, what);
}

// Checks that the file can be read (naming it and why not), then the format: given, or guessed from the content.
readers::InputFormat format_of(const char* cmd, const std::string& name, const std::string& path) {
  if (const Status in_ok = check_input_file(path); !in_ok) fail(cmd, in_ok.error().message);
  if (!name.empty()) {
    const auto f = readers::parse_input_format(name);
    if (!f) fail(cmd, "--format '" + name + "': expected imu_tk, euroc or capture");
    return *f;
  }
  const auto f = readers::guess_input_format(path);
  if (!f) fail(cmd, path + ": cannot tell the format (not imu_tk, euroc or capture); give --format");
  return *f;
}

// The raw-dump flags into ro (captures carry their format; the flags are for dumps without the header).
void apply_raw_dump_flags(const char* cmd, const RawDumpFlags& f, readers::ReadOptions& ro) {
  const auto df = raw_dump_format(f);
  if (!df) fail(cmd, df.error().message);
  if (*df && ro.format != readers::InputFormat::kCapture)
    fail(cmd, "--mask/--precision/--angles are for LPBUS raw dumps only");
  ro.data_format = *df;
}

// A progress line on stderr when it is a terminal (as imurt allan): "imurt calib multi-pose: <what>".
struct ProgressLine {
  std::string prefix;
  bool on = false;
  void say(const std::string& what) const {
    if (on) std::fprintf(stderr, "\r%s: %s\033[K", prefix.c_str(), what.c_str());
  }
  void clear() const {
    if (on) std::fprintf(stderr, "\r\033[K");
  }
};

ProgressLine progress_line(const char* cmd, bool quiet) {
  return {std::string("imurt calib ") + cmd, !quiet && ::isatty(STDERR_FILENO) != 0};
}

enum Need : unsigned { kNeedAcc = 1, kNeedGyr = 2 };

// The triads the calibration needs: a file without one is an error naming it, never a column of zeros (rule 6).
readers::Recording read(const char* cmd, const readers::ReadOptions& ro, unsigned need, const ProgressLine& p) {
  auto rec = readers::read_recording(ro, nullptr, [&p](std::uint64_t n) {
    p.say(text::format("%.2f M samples read", static_cast<double>(n) * 1e-6));
  });
  p.clear();
  if (!rec) fail(cmd, rec.error().message);
  if (rec->t_ns.empty()) fail(cmd, ro.acc_path + ": no samples");
  const bool capture = ro.format == readers::InputFormat::kCapture;
  if ((need & kNeedAcc) != 0 && rec->acc.empty())
    fail(cmd, ro.acc_path + ": holds no accelerometer samples" +
                  (capture ? " (its transmit mask has no acc raw output, bit 0)" : std::string()));
  if ((need & kNeedGyr) != 0 && rec->gyr.empty())
    fail(cmd, ro.acc_path + ": holds no gyroscope samples" +
                  (capture ? " (its transmit mask has no gyro I or II raw output, bits 2-3)" : std::string()));
  return std::move(*rec);
}

// Rule 5: a table rate the gyroscope cannot measure (beyond +-2000 deg/s) is a unit mistake, most likely deg/s: the
// refusal of the range says what the value would be in rad/s.
CLI::Validator table_rate() {
  return number_in(
      {1e-3, calib_file::kGyrFullScaleRadS, "a table rate magnitude in rad/s (2000 deg/s at most)"}, [](double r) {
        const bool deg = std::isfinite(r) && std::abs(r) > calib_file::kGyrFullScaleRadS &&
                         std::abs(r) * kDegToRad <= calib_file::kGyrFullScaleRadS;
        return deg ? text::format(": if %g is deg/s, give --rates %.6g (rad/s)", r, r * kDegToRad) : std::string();
      });
}

std::vector<double> seconds(const readers::Recording& r) {
  std::vector<double> t;
  t.reserve(r.t_ns.size());
  for (auto ns : r.t_ns) t.push_back(static_cast<double>(ns - r.t_ns.front()) * 1e-9);
  return t;
}

// "32768", "1/6258", "2.5e-4": a number or a ratio, as imu_tk users type their guesses (checked at the flag,
// ratio_in()).
double parse_number(const std::string& s) {
  const auto slash = s.find('/');
  if (slash == std::string::npos) return std::strtod(s.c_str(), nullptr);
  return std::strtod(s.substr(0, slash).c_str(), nullptr) / std::strtod(s.substr(slash + 1).c_str(), nullptr);
}

void save(const char* cmd, const std::string& path, const calib_file::CalibrationFile& f) {
  if (const Status s = calib_file::save_calibration(path, f); !s) fail(cmd, s.error().message);
  std::printf("wrote %s\n", path.c_str());
}

// ---------------- six-face ----------------

struct SixFaceArgs {
  std::string acc, gyro, format, out;
  RawDumpFlags raw;
  std::vector<double> rates;
  double g = 9.80665;
  int window = 101;
  bool quiet = false;
};

void print_linear(const char* what, const cm::LinearFitResult& r, const char* unit) {
  std::printf("%s: %zu segments:", what, r.segments.size());
  for (std::size_t i = 0; i < r.segments.size(); ++i)
    std::printf(" %s[%zu..%zu]", r.segments[i].label.c_str(), r.segments[i].interval.start, r.segments[i].interval.end);
  std::printf("\n  T (unit diagonal) +- 1 sigma:\n");
  for (int i = 0; i < 3; ++i) {
    std::printf("   ");
    for (int j = 0; j < 3; ++j) std::printf(" % .8f (%.1e)", r.model.T(i, j), r.std.T(i, j));
    std::printf("\n");
  }
  for (int j = 0; j < 3; ++j)
    std::printf("  K_%c %.10g %s per raw unit (%.2e)  1/K = %.6g   b_%c %.8g raw (%.2e)\n", "xyz"[j], r.model.K(j),
                unit, r.std.K(j), 1.0 / r.model.K(j), "xyz"[j], r.model.b(j), r.std.b(j));
  std::printf("  residual RMS %.4g raw units (max %.4g), design condition number %.3g\n", r.residuals.rms,
              r.residuals.max_abs, r.condition_number);
  for (const auto& w : r.warnings) std::printf("  note: %s\n", w.c_str());
}

void run_six_face(const SixFaceArgs& a) {
  const char* cmd = "six-face";
  if (a.acc.empty() && a.gyro.empty())
    fail(cmd, "give --acc FILE (six faces) and/or --gyro FILE --rates R (rate table)");
  const ProgressLine progress = progress_line(cmd, a.quiet);
  cm::SixFaceOptions so;
  so.gravity = a.g;
  so.window = a.window;
  cm::RateTableOptions go;
  go.window = a.window;
  cm::FileContext ctx;
  std::optional<cm::LinearFitResult> acc, gyr;
  if (!a.acc.empty()) {
    readers::ReadOptions ro;
    ro.format = format_of(cmd, a.format, a.acc);
    ro.acc_path = a.acc;
    apply_raw_dump_flags(cmd, a.raw, ro);
    const auto rec = read(cmd, ro, kNeedAcc, progress);
    acc = cm::calibrate_six_face(rec.acc, so);
    if (!acc->status) fail(cmd, a.acc + ": accelerometer: " + acc->status.error().message);
    print_linear("accelerometer", *acc, "m/s^2");
    ctx.acc_raw_counts = ro.format == readers::InputFormat::kImuTk;
  }
  if (!a.gyro.empty()) {
    if (a.rates.size() != 1 && a.rates.size() != 3) fail(cmd, "--rates: expected 1 or 3 table rates in rad/s");
    readers::ReadOptions ro;
    ro.format = format_of(cmd, a.format, a.gyro);
    ro.acc_path = a.gyro;  // imu_tk: one "t x y z" file per triad, read through the acc column
    apply_raw_dump_flags(cmd, a.raw, ro);
    // imu_tk: the gyro file is read through the acc column.
    const auto rec = read(cmd, ro, ro.format == readers::InputFormat::kImuTk ? kNeedAcc : kNeedGyr, progress);
    go.rates = a.rates.size() == 3 ? Eigen::Vector3d(a.rates[0], a.rates[1], a.rates[2])
                                   : Eigen::Vector3d::Constant(a.rates[0]);
    gyr = cm::calibrate_rate_table(ro.format == readers::InputFormat::kImuTk ? rec.acc : rec.gyr, go);
    if (!gyr->status) fail(cmd, a.gyro + ": gyroscope: " + gyr->status.error().message);
    print_linear("gyroscope (rate table)", *gyr, "rad/s");
    ctx.gyr_raw_counts = ro.format == readers::InputFormat::kImuTk;
  }
  const calib_file::CalibrationFile file =
      cm::to_calibration_file(acc ? &*acc : nullptr, so, gyr ? &*gyr : nullptr, go, ctx);
  if (!a.out.empty()) save(cmd, a.out, file);
}

// ---------------- multi-pose ----------------

struct MultiPoseArgs {
  std::string acc, gyro, format, out, imu_tk_out, plot;
  RawDumpFlags raw;
  std::string acc_bias_guess, acc_scale_guess, gyro_scale_guess;
  std::string acc_bias_knots = "auto";
  double g = 9.80665;
  double init_static = 0;
  double gyro_dt = 0;
  double acc_bias_rw = 0;
  bool reference = false, quiet = false, verbose = false;
  int window = 101;
};

void run_multi_pose(const MultiPoseArgs& a) {
  const char* cmd = "multi-pose";
  readers::ReadOptions ro;
  ro.format = format_of(cmd, a.format, a.acc);
  ro.acc_path = a.acc;
  apply_raw_dump_flags(cmd, a.raw, ro);
  if (ro.format == readers::InputFormat::kImuTk) {
    if (a.gyro.empty()) fail(cmd, "imu_tk input needs --gyro FILE (one file per triad)");
    if (const Status in_ok = check_input_file(a.gyro, "--gyro"); !in_ok) fail(cmd, in_ok.error().message);
    ro.gyr_path = a.gyro;
  } else if (!a.gyro.empty() && a.gyro != a.acc) {
    fail(cmd, "--gyro is for imu_tk input only: euroc and capture files hold both triads");
  }
  // The options first: a bad flag is reported before a long recording is read.
  cm::MultiPoseOptions o;
  o.gravity = a.g;
  o.reference_mode = a.reference;
  o.window = a.window;
  o.gyro_dt = a.gyro_dt;
  if (a.init_static > 0) o.init_static_s = a.init_static;
  const bool guesses = !a.acc_bias_guess.empty() || !a.acc_scale_guess.empty() || !a.gyro_scale_guess.empty();
  if (guesses && !a.reference) fail(cmd, "initial guesses are for --reference-mode only (the default derives them)");
  if (a.acc_bias_knots != "auto") {
    const double s = parse_number(a.acc_bias_knots);
    if (a.reference && s > 0) fail(cmd, "--acc-bias-knots is for the default mode (imu_tk's bias is constant)");
    if (!a.reference) o.acc_bias_knot_s = s;
  }
  if (a.reference && a.acc_bias_rw > 0) fail(cmd, "--acc-bias-rw is for the default mode (imu_tk's bias is constant)");
  o.acc_bias_rw = a.acc_bias_rw;
  if (!a.acc_bias_guess.empty()) o.acc_guess.b.setConstant(parse_number(a.acc_bias_guess));
  if (!a.acc_scale_guess.empty()) o.acc_guess.K.setConstant(parse_number(a.acc_scale_guess));
  if (!a.gyro_scale_guess.empty()) o.gyr_guess.K.setConstant(parse_number(a.gyro_scale_guess));
  const ProgressLine progress = progress_line(cmd, a.quiet);
  cm::set_solver_log(a.verbose);
  const auto rec = read(cmd, ro, kNeedAcc | kNeedGyr, progress);
  const std::vector<double> t = seconds(rec);
  if (progress.on) o.progress = [&progress](const std::string& stage) { progress.say(stage); };
  const auto r = cm::calibrate_multi_pose(t, rec.acc, rec.gyr, o);
  progress.clear();
  std::printf("%s", cm::format_report(r, o).c_str());
  if (!a.plot.empty() && !r.intervals.empty()) {
    cm::StaticPlotInput p;
    p.t_s = t;
    for (const auto& v : rec.acc) p.acc_norm.push_back(r.acc.model.apply(v).norm());
    p.acc_unit = "m/s^2, calibrated";
    p.statistic = cm::window_variance_norm(rec.acc, o.window);
    for (const auto& tr : r.trials)
      if (tr.k == r.chosen_k) p.threshold = tr.threshold;
    p.intervals = r.intervals;
    p.title = "static-interval detection: " + std::to_string(r.intervals.size()) +
              " intervals, k = " + std::to_string(r.chosen_k) + " (" +
              std::filesystem::path(a.acc).filename().string() + ")";
    if (const Status w = cm::write_static_detection_svg(a.plot, p); !w) fail(cmd, w.error().message);
    std::printf("wrote %s\n", a.plot.c_str());
  }
  if (!r.status) fail(cmd, r.status.error().message);
  cm::FileContext ctx;
  ctx.acc_raw_counts = ctx.gyr_raw_counts = ro.format == readers::InputFormat::kImuTk;
  ctx.settings.emplace_back("acc_source", a.acc);
  if (!a.gyro.empty()) ctx.settings.emplace_back("gyro_source", a.gyro);
  const calib_file::CalibrationFile file = cm::to_calibration_file(r, o, t, ctx);
  if (!a.out.empty()) save(cmd, a.out, file);
  if (!a.imu_tk_out.empty()) {
    for (const auto& [suffix, model] : {std::pair{"_acc.calib", r.acc.model}, std::pair{"_gyro.calib", r.gyr.model}}) {
      const std::string path = a.imu_tk_out + suffix;
      if (const Status s = calib_file::save_imu_tk_calib(path, model); !s) fail(cmd, s.error().message);
      std::printf("wrote %s\n", path.c_str());
    }
  }
  // Reference mode writes what imu_tk would, but a result that is not to be trusted exits 1 (rule 7); the reason is
  // in the report and in the file's warnings.
  if (!r.untrusted.empty()) fail(cmd, "the result is written but not to be trusted: " + r.untrusted);
}

// The options of six-face and multi-pose alike.
void add_format_gravity_options(CLI::App& cmd, std::string& format, double& g) {
  cmd.add_option("--format", format, "imu_tk | euroc | capture (default: guessed from the file)");
  cmd.add_option("--g", g, "Local gravity magnitude, m/s^2 (default 9.80665, standard gravity)")->check(site_gravity());
}

void add_calibration_output_option(CLI::App& cmd, std::string& out) {
  cmd.add_option("-o,--output", out, "Write the calibration YAML here");
}

}  // namespace

void register_calib(CLI::App& app) {
  auto* calib = app.add_subcommand("calib", "Calibrate accelerometer and gyroscope (T, K, b) from a recording");
  calib->require_subcommand(1);

  auto sf = std::make_shared<SixFaceArgs>();
  auto* six = calib->add_subcommand("six-face",
                                    "Six-position accelerometer (each axis up and down, held still) and/or rate-table "
                                    "gyroscope (each axis spun both ways at a known rate): linear least squares");
  six->add_option("--acc", sf->acc, "Recording of the six faces (imu_tk acc file, euroc CSV or capture)");
  six->add_option("--gyro", sf->gyro, "Rate-table recording (imu_tk gyro file, euroc CSV or capture)");
  six->add_option("--rates", sf->rates, "Table rate(s), rad/s: one for all axes or three (x y z)")->check(table_rate());
  add_format_gravity_options(*six, sf->format, sf->g);
  add_raw_dump_options(*six, sf->raw);
  six->add_option("--window", sf->window, "Static detector window, samples")
      ->check(integer_in(11, 100001, "a window in samples"));
  six->add_flag("-q,--quiet", sf->quiet, "No progress line on a terminal");
  add_calibration_output_option(*six, sf->out);
  six->callback([sf] { run_six_face(*sf); });

  auto mp = std::make_shared<MultiPoseArgs>();
  auto* multi = calib->add_subcommand("multi-pose",
                                      "Multi-pose calibration without equipment (imu_tk method): ~50 s still, then "
                                      "36-50 attitudes held 1-4 s each");
  multi->add_option("--acc", mp->acc, "Accelerometer file (imu_tk) or the recording (euroc, capture)")->required();
  multi->add_option("--gyro", mp->gyro, "Gyroscope file (imu_tk input)");
  add_format_gravity_options(*multi, mp->format, mp->g);
  add_raw_dump_options(*multi, mp->raw);
  multi
      ->add_option("--init-static", mp->init_static,
                   "Initial still period, s (default: detected; reference mode: 30 s as imu_tk)")
      ->check(number_in(1, 3600, "seconds"));
  multi->add_option("--window", mp->window, "Static detector window, samples (imu_tk: 101)")
      ->check(integer_in(11, 100001, "a window in samples"));
  multi->add_option("--gyro-dt", mp->gyro_dt, "Fixed gyro integration step, s (default: from the timestamps)")
      ->check(number_in(1e-5, 1, "seconds"));
  multi
      ->add_option("--acc-bias-knots", mp->acc_bias_knots,
                   "Acc bias model: auto (constant below 20 min, else drifting with knots ~300 s apart), 0 "
                   "(constant) or S (b(t) piecewise linear, knots every S seconds); default auto")
      ->check(or_word("auto", number_in(0, 1e6, "seconds")));
  multi
      ->add_option("--acc-bias-rw", mp->acc_bias_rw,
                   "Acc bias random walk K, m/s^2/sqrt(s) (= m/s^3/sqrt(Hz), as `imurt allan` reports; IG1 ~2e-4): "
                   "a random-walk prior on the bias knots (auto knots then 120 s apart); default 0 (off)")
      ->check(number_in(0, 1, "a random walk in m/s^2/sqrt(s)"));
  multi->add_flag("--reference-mode", mp->reference, "Reproduce imu_tk exactly (and take its initial guesses)");
  multi->add_option("--acc-bias-guess", mp->acc_bias_guess, "Reference mode: initial acc bias, raw (imu_tk: 32768)")
      ->check(ratio_in(-1e7, 1e7, "a bias"));
  multi->add_option("--acc-scale-guess", mp->acc_scale_guess, "Reference mode: initial acc scale (default 1)")
      ->check(ratio_in(1e-9, 1e6, "a scale"));
  multi->add_option("--gyro-scale-guess", mp->gyro_scale_guess, "Reference mode: initial gyro scale, e.g. 1/6258")
      ->check(ratio_in(1e-9, 1e6, "a scale"));
  add_calibration_output_option(*multi, mp->out);
  multi->add_option("--imu-tk-out", mp->imu_tk_out,
                    "Also write PREFIX_acc.calib and PREFIX_gyro.calib (imu_tk format)");
  multi->add_option("--plot", mp->plot, "Write an SVG of the static-interval detection");
  multi->add_flag("-q,--quiet", mp->quiet, "No progress line on a terminal");
  multi->add_flag("-v,--verbose", mp->verbose, "Show the solver's own log (Ceres/glog) on stderr");
  multi->callback([mp] { run_multi_pose(*mp); });

  register_calib_capture(*calib);
}

}  // namespace imurt::cli
