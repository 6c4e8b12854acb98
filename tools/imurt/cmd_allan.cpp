// imurt allan: Allan deviation of a static recording, noise parameters (N, K, B, Q, R) with intervals, Kalibr and
// imu_utils YAML, CSV curve and SVG plot. Logic: imurt::allan (calib/allan); docs/allan.md.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/allan/analysis.hpp"
#include "input_file.hpp"
#include "options.hpp"

namespace imurt::cli {
namespace {

struct AllanArgs {
  std::string mask, angles;  // raw LPBUS dumps only
  int precision = 0;
  std::string input, gyr_input, format, out_dir, plot, kalibr, imu_utils, csv, result, rostopic = "/imu0", name = "imu";
  double rate = 0, confidence = 0.95, max_tau_fraction = 0.1, fit_tau_min = 0;
  int points_per_decade = 10;
  bool quiet = false, allow_motion = false;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt allan", what);
}

void run(const AllanArgs& a) {
  if (const Status in_ok = check_input_file(a.input); !in_ok) fail(in_ok.error().message);
  if (!a.gyr_input.empty())
    if (const Status in_ok = check_input_file(a.gyr_input, "--gyr"); !in_ok) fail(in_ok.error().message);
  readers::ReadOptions in;
  in.acc_path = a.input;
  in.gyr_path = a.gyr_input;
  if (!a.format.empty()) {
    const auto f = readers::parse_input_format(a.format);
    if (!f) fail("--format '" + a.format + "': expected capture, euroc or imu_tk");
    in.format = *f;
  } else {
    const auto f = readers::guess_input_format(a.input);
    if (!f) fail(a.input + ": cannot tell the format (not capture, euroc or imu_tk); give --format");
    in.format = *f;
  }
  if (!a.mask.empty() || a.precision != 0 || !a.angles.empty()) {
    if (in.format != readers::InputFormat::kCapture) fail("--mask/--precision/--angles are for LPBUS raw dumps only");
    if (a.mask.empty() || a.precision == 0) fail("a raw LPBUS dump needs both --mask HEX and --precision 16|32");
    lpbus::DataFormat df;
    try {
      std::size_t used = 0;
      df.mask = static_cast<std::uint32_t>(std::stoul(a.mask, &used, 16));
      if (used != a.mask.size()) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      fail("--mask '" + a.mask + "': expected a hexadecimal transmit mask, e.g. 1080D");
    }
    df.precision32 = a.precision == 32;
    df.radians = a.angles == "rad";  // the device powers up in degrees
    in.data_format = df;
  }
  if (in.format != readers::InputFormat::kImuTk && !a.gyr_input.empty())
    fail("--gyr is for imu_tk input only (one file per triad)");
  allan::AnalysisConfig cfg;
  cfg.grid.points_per_decade = a.points_per_decade;
  cfg.max_tau_fraction = a.max_tau_fraction;
  cfg.fit.confidence = a.confidence;
  cfg.fit.fit_tau_min = a.fit_tau_min;
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO) != 0;
  allan::Progress progress;
  if (tty) {
    progress = [](std::uint64_t n) {
      std::fprintf(stderr, "\rimurt allan: %.2f M samples read", static_cast<double>(n) * 1e-6);
      return true;
    };
  }
  // Not 0: given (NaN included, which analyze_file refuses naming the flag).
  const std::optional<double> rate = a.rate != 0 ? std::optional<double>(a.rate) : std::nullopt;
  auto analysed = allan::analyze_file(in, rate, cfg, progress);
  if (tty) std::fprintf(stderr, "\r\033[K");
  if (!analysed) fail(analysed.error().message);
  const allan::AllanResult& r = *analysed;
  // Rule 7: an Allan curve of a moving sensor is not its noise (docs/allan.md, "Motion").
  if (r.motion.moving > 0) {
    char span[96];
    std::snprintf(span, sizeof span,
                  "in %llu of %llu s (t = %.0f..%.0f s); largest: ", static_cast<unsigned long long>(r.motion.moving),
                  static_cast<unsigned long long>(r.motion.windows), r.motion.first_s, r.motion.last_s);
    if (!a.allow_motion)
      fail(a.input + ": the sensor moved " + span + r.motion.what +
           ": an Allan curve of a moving sensor is not its noise; record it still (or cut the moving part), or give "
           "--allow-motion");
    std::fprintf(stderr, "imurt allan: warning: %s: the sensor moved %s%s (--allow-motion: analysed anyway)\n",
                 a.input.c_str(), span, r.motion.what.c_str());
  }
  if (r.time_repeats > 0)
    std::fprintf(stderr,
                 "imurt allan: warning: %s: %llu timestamps repeat the previous one (times printed coarser than the "
                 "sample period): accepted, the rate is the mean step (%.6g Hz)\n",
                 a.input.c_str(), static_cast<unsigned long long>(r.time_repeats), 1.0 / r.dt);

  std::string result = a.result, csv = a.csv, plot = a.plot, kalibr = a.kalibr, imu_utils = a.imu_utils;
  if (!a.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.out_dir, ec);
    if (ec) fail(a.out_dir + ": cannot create directory: " + ec.message());
    const std::filesystem::path d(a.out_dir);
    if (result.empty()) result = (d / "allan.yaml").string();
    if (csv.empty()) csv = (d / "allan.csv").string();
    if (plot.empty()) plot = (d / "allan.svg").string();
    if (kalibr.empty() && r.has_gyr && r.has_acc) kalibr = (d / "imu.yaml").string();
    if (imu_utils.empty()) imu_utils = (d / "imu_utils.yaml").string();
  }
  auto check = [](const Status& s) {
    if (!s) fail(s.error().message);
  };
  if (!result.empty()) check(allan::write_result_yaml(result, r));
  if (!csv.empty()) check(allan::write_curve_csv(csv, r));
  if (!plot.empty()) check(allan::write_svg_plot(plot, r));
  if (!kalibr.empty()) check(allan::write_kalibr_yaml(kalibr, r, a.rostopic));
  if (!imu_utils.empty()) check(allan::write_imu_utils_yaml(imu_utils, r, a.name));
  std::fputs(allan::summary_text(r).c_str(), stdout);
  if (r.gaps > 0)
    std::fprintf(stderr, "imurt allan: warning: %llu gaps in the sample times; AVAR assumes an even series\n",
                 static_cast<unsigned long long>(r.gaps));
  for (const std::string* f : {&result, &csv, &plot, &kalibr, &imu_utils})
    if (!f->empty()) std::printf("wrote %s\n", f->c_str());
}

}  // namespace

void register_allan(CLI::App& app) {
  auto a = std::make_shared<AllanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "allan",
      "Allan deviation of a static recording: white noise N, random walk K, bias instability B (+Q, R) with 95% "
      "intervals; result/Kalibr/imu_utils YAML, CSV, SVG plot");
  cmd->add_option("INPUT", a->input, "recording: capture or raw LPBUS dump, EuRoC CSV, or the imu_tk acc file")
      ->required();
  cmd->add_option("--gyr", a->gyr_input, "imu_tk only: the gyroscope file");
  cmd->add_option("--mask", a->mask, "raw LPBUS dumps: transmit mask, hex (e.g. 1080D)")->check(transmit_mask());
  cmd->add_option("--precision", a->precision, "raw LPBUS dumps: 16 or 32")
      ->check(integer_one_of({16, 32}, "a data precision in bits"));
  cmd->add_option("--angles", a->angles, "raw LPBUS dumps: gyro unit deg or rad (default deg, the power-up unit)")
      ->check(CLI::IsMember({"deg", "rad"}));
  cmd->add_option("--rate", a->rate,
                  "sample rate, Hz (default: a capture's header, else the mean step of the first seconds)")
      ->check(number_in(1e-3, 1e6, "a sample rate in Hz"));
  cmd->add_option("--format", a->format, "capture | euroc | imu_tk (default: guessed)");
  cmd->add_option("-o,--out-dir", a->out_dir,
                  "write allan.yaml, allan.csv, allan.svg, imu.yaml (Kalibr), imu_utils.yaml into DIR");
  cmd->add_option("--result", a->result, "result YAML (units, intervals, continuous and discrete values)");
  cmd->add_option("--csv", a->csv, "curve CSV: tau, adev, lower, upper, clusters, edf per axis");
  cmd->add_option("--plot", a->plot, "SVG plot (log-log ADEV per axis, fit, confidence band)");
  cmd->add_option("--kalibr", a->kalibr, "Kalibr imu.yaml");
  cmd->add_option("--imu-utils", a->imu_utils, "imu_utils-style YAML");
  cmd->add_option("--rostopic", a->rostopic, "rostopic for the Kalibr file")->capture_default_str();
  cmd->add_option("--name", a->name, "name for the imu_utils file")->capture_default_str();
  cmd->add_option("--points-per-decade", a->points_per_decade, "tau grid density")
      ->check(integer_in(1, 1000, "a tau grid density"))
      ->capture_default_str();
  cmd->add_option("--confidence", a->confidence, "two-sided confidence of the intervals")
      ->check(number_in(0.5, 0.999, "a confidence"))
      ->capture_default_str();
  cmd->add_option("--max-tau-fraction", a->max_tau_fraction, "largest tau as a fraction of the record")
      ->check(number_in(0.01, 0.5, "a fraction of the record"))
      ->capture_default_str();
  cmd->add_option("--fit-tau-min", a->fit_tau_min,
                  "s: fit only taus above this (e.g. skip an anti-alias filter's region)")
      ->check(number_in(0, 1e6, "seconds"));
  cmd->add_flag("-q,--quiet", a->quiet, "no progress line");
  cmd->add_flag("--allow-motion", a->allow_motion,
                "analyse a recording in which the sensor moved (default: an error; its curve is not the noise)");
  cmd->callback([a] { run(*a); });
}

}  // namespace imurt::cli
