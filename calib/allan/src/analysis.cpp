#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

#include "imurt/allan/analysis.hpp"

#include "imurt/clock/gaps.hpp"
#include "imurt/output/output_file.hpp"
#include "imurt/text/format.hpp"

namespace imurt::allan {

namespace {

const char* const kAxisNames[kAxes] = {"gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
constexpr double kPi = 3.14159265358979323846;

// The outputs replace an existing file only when written whole (output::OutputFile: rules 3-4).
Expected<output::OutputFile> open_out(const std::string& path) {
  return output::OutputFile::open(path);
}

Status finish(output::OutputFile& f, const std::string&) {
  return f.commit();
}

std::string unit_of(const AllanResult& r, int triad, Term t) {
  const std::string& u = triad == 0 ? r.gyr_unit : r.acc_unit;
  switch (t) {
    case kTermQ:
      return u + "*s";
    case kTermN:
      return u + "/sqrt(Hz)";
    case kTermB:
      return u;
    case kTermK:
      return u + "/s/sqrt(Hz)";
    default:
      return u + "/s";
  }
}

void emit_param(std::FILE* f, const char* indent, Term t, const ParamEstimate& p, const std::string& unit, double dt) {
  std::fprintf(f, "%s%s:\n", indent, term_name(t));
  std::fprintf(f, "%s  unit: \"%s\"\n", indent, unit.c_str());
  std::fprintf(f, "%s  present: %s\n", indent, p.present ? "true" : "false");
  std::fprintf(f, "%s  determinable: %s\n", indent, p.determinable ? "true" : "false");
  if (p.determinable) {
    std::fprintf(f, "%s  value: %.6e\n%s  lower: %.6e\n%s  upper: %.6e\n", indent, p.value, indent, p.lo, indent, p.hi);
    std::fprintf(f, "%s  edf: %.4g\n%s  tau_range_s: [%.5g, %.5g]\n", indent, p.edf, indent, p.tau_lo, p.tau_hi);
    if (t == kTermN) {
      std::fprintf(f, "%s  discrete_sigma: %.6e   # N / sqrt(dt): std of one sample\n", indent,
                   p.value / std::sqrt(dt));
      std::fprintf(f, "%s  discrete_interval: [%.6e, %.6e]\n", indent, p.lo / std::sqrt(dt), p.hi / std::sqrt(dt));
    } else if (t == kTermK) {
      std::fprintf(f, "%s  discrete_sigma: %.6e   # K * sqrt(dt): std of the bias step per sample\n", indent,
                   p.value * std::sqrt(dt));
      std::fprintf(f, "%s  discrete_interval: [%.6e, %.6e]\n", indent, p.lo * std::sqrt(dt), p.hi * std::sqrt(dt));
    }
  } else {
    std::fprintf(f, "%s  value: null\n", indent);
    if (p.upper > 0) std::fprintf(f, "%s  upper_bound: %.6e\n", indent, p.upper);
  }
  if (!p.note.empty()) std::fprintf(f, "%s  note: \"%s\"\n", indent, p.note.c_str());
}

// The motion check (AllanResult::Motion): means of 1 s windows, compared at the end with their median.
class MotionCheck {
 public:
  explicit MotionCheck(double dt)
      : dt_(dt), per_window_(std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1.0 / dt)))) {}
  void add(const AxisArray& y) {
    for (int k = 0; k < kAxes; ++k) sum_[static_cast<std::size_t>(k)] += y[static_cast<std::size_t>(k)];
    if (++in_window_ < per_window_) return;
    AxisArray m{};
    for (int k = 0; k < kAxes; ++k)
      m[static_cast<std::size_t>(k)] = sum_[static_cast<std::size_t>(k)] / static_cast<double>(in_window_);
    means_.push_back(m);
    sum_ = {};
    in_window_ = 0;
  }
  AllanResult::Motion result(bool gyr, bool acc) const {
    AllanResult::Motion out;
    out.checked = true;
    out.windows = means_.size();
    if (means_.size() < 2) return out;
    AxisArray med{};
    for (std::size_t k = 0; k < static_cast<std::size_t>(kAxes); ++k) {
      std::vector<double> v;
      v.reserve(means_.size());
      for (const AxisArray& m : means_) v.push_back(m[k]);
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      med[k] = v[v.size() / 2];
    }
    const double med_norm = std::sqrt(med[3] * med[3] + med[4] * med[4] + med[5] * med[5]);
    double worst = 0;  // the largest departure, as a multiple of its threshold
    for (std::size_t w = 0; w < means_.size(); ++w) {
      const AxisArray& m = means_[w];
      double excess = 0;
      std::string what;
      if (gyr)
        for (std::size_t k = 0; k < 3; ++k) {
          const double e = std::abs(m[k] - med[k]) / kMotionGyroRadS;
          if (e > excess) {
            excess = e;
            what = text::format("%s %.3g deg/s from its median", kAxisNames[k], std::abs(m[k] - med[k]) * 180.0 / kPi);
          }
        }
      if (acc && med_norm > 0) {
        const double n = std::sqrt(m[3] * m[3] + m[4] * m[4] + m[5] * m[5]);
        const double c = n > 0 ? (m[3] * med[3] + m[4] * med[4] + m[5] * med[5]) / (n * med_norm) : 1.0;
        const double tilt = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
        if (tilt / kMotionTiltDeg > excess) {
          excess = tilt / kMotionTiltDeg;
          what = text::format("acc direction %.3g deg from its median", tilt);
        }
        if (std::abs(n - med_norm) / kMotionAccMps2 > excess) {
          excess = std::abs(n - med_norm) / kMotionAccMps2;
          what = text::format("|acc| %.3g m/s^2 from its median", std::abs(n - med_norm));
        }
      }
      if (excess <= 1.0) continue;
      const double t = static_cast<double>(w * per_window_) * dt_;
      if (out.moving++ == 0) out.first_s = t;
      out.last_s = t;
      if (excess > worst) {
        worst = excess;
        out.what = what + text::format(" at t = %.0f s", t);
      }
    }
    return out;
  }

 private:
  double dt_;
  std::uint64_t per_window_;
  std::uint64_t in_window_ = 0;
  AxisArray sum_{};
  std::vector<AxisArray> means_;
};

}  // namespace

AllanResult analyze_sums(const AllanSums& sums, double dt, const AnalysisConfig& cfg) {
  AllanResult r;
  r.dt = dt;
  r.samples = sums.samples;
  r.curve = make_curve(sums, dt, cfg.max_tau_fraction, cfg.fit.confidence);
  for (int a = 0; a < kAxes; ++a) r.fits[a] = fit_axis(r.curve, a, cfg.fit);
  for (int tr = 0; tr < 2; ++tr) {
    const auto& axes = r.fits;  // the triad's three axes: 3 tr, 3 tr + 1, 3 tr + 2
    const std::size_t a0 = std::size_t{3} * static_cast<std::size_t>(tr);
    for (int j = 0; j < kTerms; ++j)
      r.combined[tr][j] =
          combine({&axes[a0].p[j], &axes[a0 + 1].p[j], &axes[a0 + 2].p[j]}, static_cast<Term>(j), cfg.fit.confidence);
  }
  return r;
}

Expected<AllanResult> analyze_file(const readers::ReadOptions& in, std::optional<double> rate_hz,
                                   const AnalysisConfig& cfg, const Progress& progress) {
  if (Status grid = check_grid(cfg.grid); !grid) return fail(std::move(grid).error());
  // The rate first (a flag, a capture header, or the mean step over the first seconds: readers::sample_rate, the
  // inference every reader shares), so gaps are told against the period from the first sample on.
  double dt = 0;
  if (rate_hz) {
    if (!(*rate_hz > 0) || !std::isfinite(*rate_hz)) return fail("--rate: expected a positive rate in Hz");
    dt = 1.0 / *rate_hz;
  } else {
    const auto sr = readers::sample_rate(in);
    if (!sr) return fail(sr.error());
    dt = 1.0 / sr->hz;
  }
  // Gaps are counted as the clock mapper counts them (clock::missing_before): LPBUS sensor times come in 2 ms counts
  // (400 Hz alternates 2 and 4 ms steps), text times in ns.
  const Nanoseconds period_ns = static_cast<Nanoseconds>(std::llround(dt * 1e9));
  const Nanoseconds count_ns = in.format == readers::InputFormat::kCapture ? lpbus::kTickNs : 0;
  AllanAccumulator acc(cfg.grid);
  AxisArray y{};
  Nanoseconds t_prev = 0, print_count = 0;
  std::uint64_t n = 0, gaps = 0, repeats = 0;
  bool any_gyr = false, any_acc = false, cancelled = false;
  MotionCheck motion(dt);
  Status read = readers::for_each_sample(in, [&](const readers::TimedSample& s) {
    // A triad missing from one sample holds its previous value (sample-and-hold keeps the index grid).
    if (s.has_gyr) {
      any_gyr = true;
      for (int k = 0; k < 3; ++k) y[k] = s.gyr[k];
    }
    if (s.has_acc) {
      any_acc = true;
      for (int k = 0; k < 3; ++k) y[3 + k] = s.acc[k];
    }
    acc.add(y);
    motion.add(y);
    if (n > 0) {
      const Nanoseconds d = s.t_ns - t_prev;
      // Text times that repeat are printed coarser than the period: their steps are whole print counts (the
      // smallest step that advances), which a gap must exceed, as LPBUS's 2 ms counts.
      if (d == 0 && count_ns == 0) ++repeats;
      if (d > 0 && (print_count == 0 || d < print_count)) print_count = d;
      const Nanoseconds tick = repeats > 0 && count_ns == 0 ? print_count : count_ns;
      if (d > 0 && clock::missing_before(d, period_ns, tick) > 0) ++gaps;
    }
    t_prev = s.t_ns;
    ++n;
    if (progress && (n & 0x3ffff) == 0 && !progress(n)) {
      cancelled = true;
      return false;
    }
    return true;
  });
  if (!read) return fail(std::move(read).error());
  if (cancelled) return fail(in.acc_path + ": cancelled");
  if (n < 16) return fail(in.acc_path + ": " + std::to_string(n) + " samples, expected at least 16 for an Allan curve");
  AllanSums sums;
  acc.copy_sums(sums);
  AllanResult out = analyze_sums(sums, dt, cfg);
  out.source = in.acc_path + (in.gyr_path.empty() ? "" : " + " + in.gyr_path);
  out.gaps = gaps;
  out.has_gyr = any_gyr;
  out.has_acc = any_acc;
  out.time_repeats = repeats;
  out.accumulator_bytes = acc.memory_bytes();
  if (in.format == readers::InputFormat::kImuTk)
    out.gyr_unit = out.acc_unit = "counts";
  else
    out.motion = motion.result(any_gyr, any_acc);
  return out;
}

Status write_result_yaml(const std::string& path, const AllanResult& r) {
  auto f = open_out(path);
  if (!f) return fail(f.error());
  std::FILE* o = f->file();
  std::fprintf(
      o,
      "# imurt allan result. Convention: IEEE Std 952 continuous-time noise densities.\n"
      "#   AVAR(tau) = 3 Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2\n"
      "#   N white noise density (= ADEV of the -1/2 line at tau = 1 s), K bias random walk density (= ADEV of\n"
      "#   the +1/2 line at tau = 3 s), B bias instability (flat part / 0.664), Q quantisation, R rate ramp.\n"
      "#   Discrete equivalents for this record's sample interval dt: sigma_d = N / sqrt(dt) (std of one\n"
      "#   sample), sigma_bd = K * sqrt(dt) (std of the bias step per sample).\n"
      "#   lower/upper: %.0f%% chi-square interval (EDF per NIST SP 1065); value null = not determinable.\n"
      "#   'combined': RMS over the three axes (the isotropic value Kalibr and VIO filters take).\n",
      r.curve.confidence * 100);
  std::fprintf(o, "source: \"%s\"\nsamples: %llu\nsample_interval_s: %.9g\nrate_hz: %.6g\nduration_s: %.6g\n",
               r.source.c_str(), static_cast<unsigned long long>(r.samples), r.dt, 1.0 / r.dt, r.duration_s());
  std::fprintf(o, "gaps: %llu\ntime_repeats: %llu\n", static_cast<unsigned long long>(r.gaps),
               static_cast<unsigned long long>(r.time_repeats));
  if (!r.motion.checked)
    std::fprintf(o, "motion: \"not checked (counts of unknown scale)\"\n");
  else if (r.motion.moving == 0)
    std::fprintf(o, "motion: \"none (%llu windows of 1 s)\"\n", static_cast<unsigned long long>(r.motion.windows));
  else
    std::fprintf(o, "motion: \"MOVED in %llu of %llu windows of 1 s, t = %.0f..%.0f s, largest: %s\"\n",
                 static_cast<unsigned long long>(r.motion.moving), static_cast<unsigned long long>(r.motion.windows),
                 r.motion.first_s, r.motion.last_s, r.motion.what.c_str());
  std::fprintf(o, "confidence: %.3g\ntau_range_s: [%.6g, %.6g]\npoints: %zu\n", r.curve.confidence,
               r.curve.points.empty() ? 0.0 : r.curve.points.front().tau,
               r.curve.points.empty() ? 0.0 : r.curve.points.back().tau, r.curve.points.size());
  for (int tr = 0; tr < 2; ++tr) {
    if (tr == 0 ? !r.has_gyr : !r.has_acc) continue;
    std::fprintf(o, "%s:\n  rate_unit: \"%s\"\n", tr == 0 ? "gyroscope" : "accelerometer",
                 (tr == 0 ? r.gyr_unit : r.acc_unit).c_str());
    std::fprintf(o, "  combined:\n");
    for (int j = 0; j < kTerms; ++j)
      emit_param(o, "    ", static_cast<Term>(j), r.combined[tr][j], unit_of(r, tr, static_cast<Term>(j)), r.dt);
    for (int k = 0; k < 3; ++k) {
      std::fprintf(o, "  %c:\n", "xyz"[k]);
      for (int j = 0; j < kTerms; ++j)
        emit_param(o, "    ", static_cast<Term>(j), r.fits[3 * tr + k].p[j], unit_of(r, tr, static_cast<Term>(j)),
                   r.dt);
    }
  }
  return finish(*f, path);
}

namespace {
// One number for a consumer that needs one (Kalibr, imu_utils): the value when determinable, else its upper bound
// with the words "not determinable" on the same line, as the terminal and allan.yaml say it; never a 0, which a
// VIO filter would read as "no noise". No bound either: an error naming the term.
Status single_value(const std::string& path, const char* key, const ParamEstimate& p, double& v, std::string& note) {
  if (p.determinable && p.value > 0) {
    v = p.value;
    note.clear();
    return {};
  }
  if (p.upper > 0 && std::isfinite(p.upper)) {
    v = p.upper;
    note = "   # not determinable: upper bound (record too short; allan.yaml has the reason)";
    return {};
  }
  return fail(path + ": " + key + " is not determinable and has no upper bound: not written (never a 0, which " +
              "a filter would read as no noise)");
}

std::string motion_comment(const AllanResult& r) {
  if (r.motion.moving == 0) return "";
  return text::format("# WARNING: the sensor moved in %.0f of %.0f s (", static_cast<double>(r.motion.moving),
                      static_cast<double>(r.motion.windows)) +
         r.motion.what + "): these are not its noise parameters\n";
}
}  // namespace

Status write_kalibr_yaml(const std::string& path, const AllanResult& r, const std::string& rostopic) {
  if (!r.has_gyr || !r.has_acc)
    return fail(path + ": Kalibr needs both gyroscope and accelerometer, the input has only one triad");
  auto f = open_out(path);
  if (!f) return fail(f.error());
  std::FILE* o = f->file();
  const auto& g = r.combined[0];
  const auto& a = r.combined[1];
  std::fprintf(o,
               "# Kalibr IMU noise model (imu.yaml) written by imurt allan from %s.\n"
               "# Continuous-time densities (Kalibr converts to discrete with update_rate itself):\n"
               "#   *_noise_density: white noise N, gyro rad/s/sqrt(Hz), acc m/s^2/sqrt(Hz)\n"
               "#   *_random_walk:   bias random walk K, gyro rad/s^2/sqrt(Hz), acc m/s^3/sqrt(Hz)\n"
               "# Values are the RMS over the three axes, measured on a static record; Kalibr users commonly inflate\n"
               "# them (x2..x10) to cover vibration and temperature that a still bench does not show.\n",
               r.source.c_str());
  std::fputs(motion_comment(r).c_str(), o);
  static const char* const kKeys[4] = {"accelerometer_noise_density", "accelerometer_random_walk",
                                       "gyroscope_noise_density", "gyroscope_random_walk"};
  const ParamEstimate* const params[4] = {&a[kTermN], &a[kTermK], &g[kTermN], &g[kTermK]};
  for (int i = 0; i < 4; ++i) {
    double v = 0;
    std::string note;
    if (Status s = single_value(path, kKeys[i], *params[i], v, note); !s) {
      f->abandon();
      return s;
    }
    if (params[i]->determinable)
      note = text::format("   # %.0f%% [%.3e, %.3e]", r.curve.confidence * 100, params[i]->lo, params[i]->hi);
    std::fprintf(o, "%s: %.6e%s\n", kKeys[i], v, note.c_str());
  }
  std::fprintf(o, "rostopic: %s\nupdate_rate: %.6g   # Hz, of the analysed record\n", rostopic.c_str(), 1.0 / r.dt);
  return finish(*f, path);
}

Status write_imu_utils_yaml(const std::string& path, const AllanResult& r, const std::string& name) {
  auto f = open_out(path);
  if (!f) return fail(f.error());
  std::FILE* o = f->file();
  std::fprintf(
      o,
      "%%YAML:1.0\n"
      "# imu_utils-style noise file written by imurt allan from %s.\n"
      "# UNLIKE imu_utils itself, the numbers here are continuous-time densities (the same as Kalibr):\n"
      "#   *_n: white noise density N (gyr rad/s/sqrt(Hz), acc m/s^2/sqrt(Hz)), read at tau = 1 s;\n"
      "#   *_w: bias random walk density K (gyr rad/s^2/sqrt(Hz), acc m/s^3/sqrt(Hz)), read at tau = 3 s.\n"
      "# Discrete per-sample values for %.6g Hz: sigma_d = n * sqrt(rate), sigma_bd = w / sqrt(rate).\n"
      "# avg-axis: RMS of the three axes. A value commented 'not determinable' is its upper bound (record too\n"
      "# short), never a measurement; no value is ever 0.\n"
      "%s"
      "---\n"
      "type: IMU\nname: %s\n",
      r.source.c_str(), 1.0 / r.dt, motion_comment(r).c_str(), name.c_str());
  for (int tr = 0; tr < 2; ++tr) {
    if (tr == 0 ? !r.has_gyr : !r.has_acc) continue;
    const char* key = tr == 0 ? "gyr" : "acc";
    std::fprintf(o, "%s:\n   unit: \"%s: %s/sqrt(Hz), %s: %s/s/sqrt(Hz)\"\n", tr == 0 ? "Gyr" : "Acc",
                 tr == 0 ? "gyr_n" : "acc_n", (tr == 0 ? r.gyr_unit : r.acc_unit).c_str(), tr == 0 ? "gyr_w" : "acc_w",
                 (tr == 0 ? r.gyr_unit : r.acc_unit).c_str());
    auto block = [&](const char* label, const ParamEstimate& n, const ParamEstimate& k) -> Status {
      std::fprintf(o, "   %s:\n", label);
      for (const auto& [suffix, p] : {std::pair{"_n", &n}, std::pair{"_w", &k}}) {
        double v = 0;
        std::string note;
        const std::string field = std::string(key) + suffix;
        if (Status s = single_value(path, (std::string(label) + "." + field).c_str(), *p, v, note); !s) return s;
        if (p->determinable) note.clear();
        std::fprintf(o, "      %s: %.6e%s\n", field.c_str(), v, note.c_str());
      }
      return {};
    };
    if (Status s = block("avg-axis", r.combined[tr][kTermN], r.combined[tr][kTermK]); !s) {
      f->abandon();
      return s;
    }
    for (int k = 0; k < 3; ++k) {
      const std::string label = std::string(1, "xyz"[k]) + "-axis";
      if (Status s = block(label.c_str(), r.fits[3 * tr + k].p[kTermN], r.fits[3 * tr + k].p[kTermK]); !s) {
        f->abandon();
        return s;
      }
    }
  }
  return finish(*f, path);
}

Status write_curve_csv(const std::string& path, const AllanResult& r) {
  auto f = open_out(path);
  if (!f) return fail(f.error());
  std::FILE* o = f->file();
  std::fprintf(o, "tau_s");
  for (int a = 0; a < kAxes; ++a) {
    if (!r.axis_present(a)) continue;
    const char* n = kAxisNames[a];
    std::fprintf(o, ",%s_adev,%s_lower,%s_upper,%s_clusters,%s_edf", n, n, n, n, n);
  }
  std::fprintf(o, "\n");
  for (const AllanPoint& p : r.curve.points) {
    std::fprintf(o, "%.9g", p.tau);
    for (int a = 0; a < kAxes; ++a) {
      if (!r.axis_present(a)) continue;
      std::fprintf(o, ",%.6e,%.6e,%.6e,%llu,%.5g", std::sqrt(p.avar[a]), std::sqrt(p.lo[a]), std::sqrt(p.hi[a]),
                   static_cast<unsigned long long>(p.clusters), p.edf[a]);
    }
    std::fprintf(o, "\n");
  }
  return finish(*f, path);
}

std::string summary_text(const AllanResult& r) {
  std::ostringstream s;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%llu samples at %.6g Hz (%.1f s), %zu tau points %.3g..%.3g s, %llu gaps\n",
                static_cast<unsigned long long>(r.samples), 1.0 / r.dt, r.duration_s(), r.curve.points.size(),
                r.curve.points.empty() ? 0.0 : r.curve.points.front().tau,
                r.curve.points.empty() ? 0.0 : r.curve.points.back().tau, static_cast<unsigned long long>(r.gaps));
  s << buf;
  for (int a = 0; a < kAxes; ++a) {
    if (!r.axis_present(a)) continue;
    const AxisFit& f = r.fits[a];
    const std::string& u = a < 3 ? r.gyr_unit : r.acc_unit;
    if (f.p[kTermN].determinable)
      std::snprintf(buf, sizeof buf, "  %s: N %.4e [%.4e, %.4e] %s/sqrt(Hz)", kAxisNames[a], f.p[kTermN].value,
                    f.p[kTermN].lo, f.p[kTermN].hi, u.c_str());
    else
      std::snprintf(buf, sizeof buf, "  %s: N not determinable (upper bound %.4e %s/sqrt(Hz))", kAxisNames[a],
                    f.p[kTermN].upper, u.c_str());
    s << buf;
    if (f.p[kTermK].determinable)
      std::snprintf(buf, sizeof buf, "; K %.4e [%.4e, %.4e] %s/s/sqrt(Hz)", f.p[kTermK].value, f.p[kTermK].lo,
                    f.p[kTermK].hi, u.c_str());
    else
      std::snprintf(buf, sizeof buf, "; K not determinable (upper bound %.4e %s/s/sqrt(Hz))", f.p[kTermK].upper,
                    u.c_str());
    s << buf;
    if (f.p[kTermB].determinable) {
      std::snprintf(buf, sizeof buf, "; B %.4e [%.4e, %.4e] %s", f.p[kTermB].value, f.p[kTermB].lo, f.p[kTermB].hi,
                    u.c_str());
      s << buf;
    }
    if (f.p[kTermQ].determinable) {
      std::snprintf(buf, sizeof buf, "; Q %.4e [%.4e, %.4e] %s*s", f.p[kTermQ].value, f.p[kTermQ].lo, f.p[kTermQ].hi,
                    u.c_str());
      s << buf;
    }
    if (f.p[kTermR].determinable) {
      std::snprintf(buf, sizeof buf, "; R %.4e [%.4e, %.4e] %s/s", f.p[kTermR].value, f.p[kTermR].lo, f.p[kTermR].hi,
                    u.c_str());
      s << buf;
    }
    s << "\n";
  }
  return s.str();
}

}  // namespace imurt::allan
