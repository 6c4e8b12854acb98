// Calibration YAML and imu_tk .calib reading/writing. Every failure returns an error naming the file, the key and
// (from yaml-cpp marks) the line and column; yaml-cpp exceptions never escape.
#include "imurt/calib_file/calib_file.hpp"

#include <Eigen/SVD>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <sstream>

#include "imurt/core/enum_names.hpp"
#include "imurt/output/output_file.hpp"
#include "imurt/text/format.hpp"
#include "imurt/text/yaml.hpp"

namespace imurt::calib_file {
namespace {

constexpr const char* kConvention = "a = T K (raw - b)";
constexpr double kMaxCondition = 1e8;     // beyond this T K is numerically singular for a corrector
constexpr double kDiagTolerance = 1e-12;  // T's diagonal is a convention, not an estimate: it must be 1

text::YamlField vec3_field(const text::YamlReader& y, const char* name, Eigen::Vector3d& out, std::string required) {
  return y.numbers_field(name, {out.data(), 3}, std::move(required));
}

text::YamlField mat3_field(const text::YamlReader& y, const char* name, Eigen::Matrix3d& out, std::string required) {
  return y.matrix_field(name, 3, 3, {out.data(), 9}, std::move(required));
}

// A unit name checked by parse (parse_raw_unit / parse_output_unit).
template <class Unit, class Parse>
text::YamlField unit_field(const text::YamlReader& y, const char* name, Unit& out, Parse parse, const char* units) {
  return {name,
          [&y, &out, parse, units](const YAML::Node& v, const std::string& key) -> Status {
            const auto s = y.string(v, key);
            if (!s) return fail(s.error());
            const auto u = parse(*s);
            if (!u) return y.fail(v, key, "unknown unit '" + *s + "' (expected " + units + ")");
            out = *u;
            return {};
          },
          std::string("a unit (") + units + ")"};
}

Status read_std(const text::YamlReader& y, const YAML::Node& n, const std::string& key, TriadStd& st) {
  const Status s =
      y.read_map(n, key,
                 {mat3_field(y, "T", st.T, "standard deviations"), vec3_field(y, "K", st.K, "standard deviations"),
                  vec3_field(y, "b", st.b, "standard deviations")},
                 "a map with T, K, b");
  if (!s) return s;
  if ((st.T.array() < 0).any() || (st.K.array() < 0).any() || (st.b.array() < 0).any())
    return y.fail(n, key, "standard deviations must be >= 0");
  return {};
}

Status read_residuals(const text::YamlReader& y, const YAML::Node& n, const std::string& key, ResidualStats& rs) {
  const text::YamlField count{"count", [&](const YAML::Node& v, const std::string& k) -> Status {
                                const auto c = y.number(v, k);
                                if (!c) return fail(c.error());
                                if (*c < 0 || *c != std::floor(*c)) return y.fail(v, k, "expected an integer >= 0");
                                rs.count = static_cast<std::uint64_t>(*c);
                                return {};
                              }};
  const text::YamlField per_pose{"per_pose_rms", [&](const YAML::Node& v, const std::string& k) -> Status {
                                   if (!v.IsSequence()) return y.fail(v, k, "expected a sequence of numbers");
                                   for (std::size_t i = 0; i < v.size(); ++i) {
                                     const auto x = y.number(v[i], text::element(k, i));
                                     if (!x) return fail(x.error());
                                     rs.per_pose_rms.push_back(*x);
                                   }
                                   return {};
                                 }};
  return y.read_map(n, key,
                    {y.string_field("unit", rs.unit), count, y.number_field("rms", rs.rms),
                     y.number_field("max_abs", rs.max_abs), y.number_field("final_cost", rs.final_cost), per_pose});
}

Status read_triad(const text::YamlReader& y, const YAML::Node& n, const std::string& key, bool is_gyro,
                  TriadCalibration& t) {
  const text::YamlField std_dev{"std", [&](const YAML::Node& v, const std::string& k) -> Status {
                                  TriadStd st;
                                  if (Status s = read_std(y, v, k, st); !s) return s;
                                  t.std = st;
                                  return {};
                                }};
  const text::YamlField residuals{"residuals", [&](const YAML::Node& v, const std::string& k) -> Status {
                                    ResidualStats rs;
                                    if (Status s = read_residuals(y, v, k, rs); !s) return s;
                                    t.residuals = rs;
                                    return {};
                                  }};
  const text::YamlField condition{"condition_number", [&](const YAML::Node& v, const std::string& k) -> Status {
                                    const auto c = y.number(v, k);
                                    if (!c) return fail(c.error());
                                    t.condition_number = *c;
                                    return {};
                                  }};
  const Status s = y.read_map(
      n, key,
      {unit_field(y, "raw_unit", t.raw_unit, parse_raw_unit, "count, m/s^2, g, rad/s or deg/s"),
       unit_field(y, "output_unit", t.output_unit, parse_output_unit, "m/s^2 or rad/s"),
       mat3_field(y, "T", t.model.T, "3 rows of 3 numbers"), vec3_field(y, "K", t.model.K, "a sequence of 3 numbers"),
       vec3_field(y, "b", t.model.b, "a sequence of 3 numbers"), std_dev, residuals, condition},
      "a map with raw_unit, output_unit, T, K, b");
  if (!s) return s;
  if (const Status v = validate_triad(t, is_gyro, key); !v) return y.fail(n, "", v.error().message);
  return {};
}

Expected<CalibrationFile> read_file(const text::YamlReader& y) {
  CalibrationFile f;
  const YAML::Node& root = y.root();
  const text::YamlField version{"imurt_calibration",
                                [&](const YAML::Node& v, const std::string& k) -> Status {
                                  const auto ver = y.number(v, k);
                                  if (!ver) return fail(ver.error());
                                  if (*ver != 1.0) return y.fail(v, k, "unsupported version (expected 1)");
                                  f.version = 1;
                                  return {};
                                },
                                "the format version (1)"};
  const text::YamlField convention{"convention",
                                   [&](const YAML::Node& v, const std::string& k) -> Status {
                                     const auto c = y.string(v, k);
                                     if (!c) return fail(c.error());
                                     if (*c != kConvention)
                                       return y.fail(
                                           v, k, "expected \"" + std::string(kConvention) + "\", got \"" + *c + "\"");
                                     return {};
                                   },
                                   std::string("\"") + kConvention + "\""};
  const text::YamlField device{
      "device", [&](const YAML::Node& v, const std::string& k) {
        return y.read_map(v, k,
                          {y.string_field("model", f.device.model), y.string_field("serial", f.device.serial),
                           y.string_field("firmware", f.device.firmware)},
                          "a map with model, serial, firmware");
      }};
  const text::YamlField settings{"settings", [&](const YAML::Node& v, const std::string& k) -> Status {
                                   if (v.IsNull()) return {};
                                   if (!v.IsMap()) return y.fail(v, k, "expected a map of key: value");
                                   for (const auto& kv : v) {
                                     const auto value = y.string(kv.second, text::child(k, kv.first.Scalar()));
                                     if (!value) return fail(value.error());
                                     f.settings.emplace_back(kv.first.Scalar(), *value);
                                   }
                                   return {};
                                 }};
  const text::YamlField warnings{"warnings", [&](const YAML::Node& v, const std::string& k) -> Status {
                                   if (v.IsNull()) return {};
                                   if (!v.IsSequence()) return y.fail(v, k, "expected a sequence of strings");
                                   for (std::size_t i = 0; i < v.size(); ++i) {
                                     const auto w = y.string(v[i], text::element(k, i));
                                     if (!w) return fail(w.error());
                                     f.warnings.push_back(*w);
                                   }
                                   return {};
                                 }};
  auto triad = [&](const char* name, bool is_gyro, std::optional<TriadCalibration>& out) {
    return text::YamlField{name, [&y, is_gyro, &out](const YAML::Node& v, const std::string& k) -> Status {
                             TriadCalibration t;
                             if (Status s = read_triad(y, v, k, is_gyro, t); !s) return s;
                             out = t;
                             return {};
                           }};
  };
  const Status s = y.read_map(root, "",
                              {version, convention, y.string_field("date", f.date, "an ISO 8601 date"), device,
                               y.string_field("method", f.method, "the method name"), settings,
                               triad("accelerometer", false, f.acc), triad("gyroscope", true, f.gyr), warnings},
                              "a YAML map at the top level (an imurt calibration file)");
  if (!s) return fail(s.error());
  if (!f.acc && !f.gyr)
    return y.fail(root, "accelerometer", "missing, expected at least one of 'accelerometer' and 'gyroscope'");
  return f;
}

void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << text::YamlNumbers{{v.data(), 3}};
}
void emit_mat(YAML::Emitter& e, const Eigen::Matrix3d& m) {
  e << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) emit_vec(e, m.row(r).transpose());
  e << YAML::EndSeq;
}

void emit_triad(YAML::Emitter& e, const TriadCalibration& t) {
  e << YAML::BeginMap;
  e << YAML::Key << "raw_unit" << YAML::Value << to_string(t.raw_unit);
  e << YAML::Key << "output_unit" << YAML::Value << to_string(t.output_unit);
  e << YAML::Key << "T" << YAML::Value;
  emit_mat(e, t.model.T);
  e << YAML::Key << "K" << YAML::Value;
  emit_vec(e, t.model.K);
  e << YAML::Key << "b" << YAML::Value;
  emit_vec(e, t.model.b);
  if (t.std) {
    e << YAML::Key << "std" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "T" << YAML::Value;
    emit_mat(e, t.std->T);
    e << YAML::Key << "K" << YAML::Value;
    emit_vec(e, t.std->K);
    e << YAML::Key << "b" << YAML::Value;
    emit_vec(e, t.std->b);
    e << YAML::EndMap;
  }
  if (t.residuals) {
    const ResidualStats& r = *t.residuals;
    e << YAML::Key << "residuals" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "unit" << YAML::Value << r.unit;
    e << YAML::Key << "count" << YAML::Value << r.count;
    e << YAML::Key << "rms" << YAML::Value << text::YamlNumber{r.rms};
    e << YAML::Key << "max_abs" << YAML::Value << text::YamlNumber{r.max_abs};
    e << YAML::Key << "final_cost" << YAML::Value << text::YamlNumber{r.final_cost};
    e << YAML::Key << "per_pose_rms" << YAML::Value << text::YamlNumbers{r.per_pose_rms};
    e << YAML::EndMap;
  }
  if (t.condition_number) e << YAML::Key << "condition_number" << YAML::Value << text::YamlNumber{*t.condition_number};
  e << YAML::EndMap;
}

bool all_finite(const TriadCalibration& t) {
  if (!t.model.T.allFinite() || !t.model.K.allFinite() || !t.model.b.allFinite()) return false;
  if (t.std && (!t.std->T.allFinite() || !t.std->K.allFinite() || !t.std->b.allFinite())) return false;
  if (t.residuals) {
    const auto& r = *t.residuals;
    if (!std::isfinite(r.rms) || !std::isfinite(r.max_abs) || !std::isfinite(r.final_cost)) return false;
    for (double v : r.per_pose_rms)
      if (!std::isfinite(v)) return false;
  }
  if (t.condition_number && !std::isfinite(*t.condition_number)) return false;
  return true;
}

double condition_of(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m);
  const Eigen::Vector3d sv = svd.singularValues();  // NOLINT(performance-unnecessary-copy-initialization)
  return sv(2) > 0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
}

// SI units per raw unit of a triad's raw input (0: counts, unknown).
double si_per_raw(RawUnit u) {
  switch (u) {
    case RawUnit::kCount:
      return 0;
    case RawUnit::kG:
      return kStandardGravity;
    case RawUnit::kDegPerSecond:
      return kDegToRad;
    default:
      return 1;
  }
}

bool near(double x, double target) {
  return std::abs(x / target - 1.0) < 0.1;
}

// The likely mistake behind a scale K (SI per SI) far from 1.
std::string scale_hint(double k, bool is_gyro, RawUnit raw) {
  const char* unit = to_string(raw);
  if (!is_gyro && near(k, 1.0 / kStandardGravity))
    return std::string(": K is 1/9.81 of what raw_unit '") + unit +
           "' implies: g and m/s^2 mixed up (raw data in m/s^2 labelled g, or K converting the wrong way)";
  if (!is_gyro && near(k, kStandardGravity))
    return std::string(": K is 9.81 times what raw_unit '") + unit + "' implies: the raw data is probably in g";
  if (is_gyro && near(k, kDegToRad))
    return std::string(": K is 1/57.3 of what raw_unit '") + unit + "' implies: the raw data is probably in deg/s";
  if (is_gyro && near(k, 1.0 / kDegToRad))
    return std::string(": K is 57.3 times what raw_unit '") + unit + "' implies: the raw data is probably in rad/s";
  for (const double f : {2.0, 4.0, 8.0, 0.5, 0.25, 0.125})
    if (near(k, f))
      return text::format(
          ": a factor of %g: the device's range setting differs from the one the data was decoded "
          "with",
          f);
  return ": not a sensor's scale factor (MEMS: within a few percent of 1)";
}

// Rule 5: values a real sensor cannot have (the limits are in the header).
Status check_physics(const TriadCalibration& t, bool is_gyro, const std::string& field) {
  const double ct = condition_of(t.model.T);
  if (!(ct <= kMaxMisalignmentCondition))
    return fail(
        text::format("%s.T: near-singular misalignment (condition number %.3g, expected <= %g: a real IMU's "
                     "axes are orthogonal to a degree or two)",
                     field.c_str(), ct, kMaxMisalignmentCondition));
  const double si = si_per_raw(t.raw_unit);
  if (si == 0) return {};  // counts: scale unknown
  for (int i = 0; i < 3; ++i) {
    const double k = std::abs(t.model.K(i)) / si;
    if (k < kScaleMin || k > kScaleMax)
      return fail(text::format("%s.K: scale K[%d] = %.6g %s per %s is %.4g, expected %g..%g", field.c_str(), i,
                               t.model.K(i), is_gyro ? "rad/s" : "m/s^2", to_string(t.raw_unit), k, kScaleMin,
                               kScaleMax) +
                  scale_hint(k, is_gyro, t.raw_unit));
  }
  const double full = is_gyro ? kGyrFullScaleRadS : kAccFullScaleMps2;
  for (int i = 0; i < 3; ++i) {
    const double b = std::abs(t.model.b(i)) * si;
    if (b > full) {
      std::string hint;
      if (!is_gyro && t.raw_unit == RawUnit::kG && std::abs(t.model.b(i)) <= kAccFullScaleMps2)
        hint = ": if b is in m/s^2, raw_unit should be m/s^2";
      if (is_gyro && t.raw_unit == RawUnit::kRadPerSecond && std::abs(t.model.b(i)) * kDegToRad <= full)
        hint = ": b looks like deg/s (raw_unit deg/s)";
      return fail(text::format("%s.b: bias b[%d] = %.6g %s is %.4g %s, beyond the sensor's full scale of %.4g %s "
                               "(+-%s)",
                               field.c_str(), i, t.model.b(i), to_string(t.raw_unit), b, is_gyro ? "rad/s" : "m/s^2",
                               full, is_gyro ? "rad/s" : "m/s^2", is_gyro ? "2000 deg/s" : "16 g") +
                  hint);
    }
  }
  return {};
}

}  // namespace

std::string site_gravity_hint(double g) {
  std::string hint;
  if (std::isfinite(g)) {
    if (near(g, 1.0))
      hint = ": that is 1 g; give m/s^2 (e.g. 9.81)";
    else if (near(g, 32.174))
      hint = ": that looks like ft/s^2; give m/s^2 (32.17 ft/s^2 = 9.81 m/s^2)";
    else if (near(g, 980.665))
      hint = ": that looks like cm/s^2 (Gal); give m/s^2";
    else if (near(g, 9.80665))
      hint = ": no place on the Earth's surface has it";
  }
  return hint;
}

Status check_site_gravity(double g) {
  if (std::isfinite(g) && g >= kSiteGravityMin && g <= kSiteGravityMax) return {};
  const std::string hint = site_gravity_hint(g);
  return fail(
      text::format("%g m/s^2 is not a site gravity (expected %g..%g m/s^2)", g, kSiteGravityMin, kSiteGravityMax) +
      hint);
}

namespace {
constexpr EnumNames<RawUnit, 5> kRawUnitNames{{{RawUnit::kCount, "count"},
                                               {RawUnit::kMetersPerSecond2, "m/s^2"},
                                               {RawUnit::kG, "g"},
                                               {RawUnit::kRadPerSecond, "rad/s"},
                                               {RawUnit::kDegPerSecond, "deg/s"}}};
constexpr EnumNames<OutputUnit, 2> kOutputUnitNames{
    {{OutputUnit::kMetersPerSecond2, "m/s^2"}, {OutputUnit::kRadPerSecond, "rad/s"}}};
}  // namespace

const char* to_string(RawUnit u) noexcept {
  return enum_name(u, kRawUnitNames);
}
const char* to_string(OutputUnit u) noexcept {
  return u == OutputUnit::kMetersPerSecond2 ? "m/s^2" : "rad/s";
}

std::optional<RawUnit> parse_raw_unit(const std::string& s) noexcept {
  return parse_enum(s, kRawUnitNames);
}
std::optional<OutputUnit> parse_output_unit(const std::string& s) noexcept {
  return parse_enum(s, kOutputUnitNames);
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Status validate_triad(const TriadCalibration& t, bool is_gyro, const std::string& field) {
  if (!all_finite(t)) return fail(field + ": expected finite numbers, found NaN or inf");
  const bool raw_ok = is_gyro ? (t.raw_unit == RawUnit::kCount || t.raw_unit == RawUnit::kRadPerSecond ||
                                 t.raw_unit == RawUnit::kDegPerSecond)
                              : (t.raw_unit == RawUnit::kCount || t.raw_unit == RawUnit::kMetersPerSecond2 ||
                                 t.raw_unit == RawUnit::kG);
  if (!raw_ok)
    return fail(field + ".raw_unit: '" + to_string(t.raw_unit) + "' is not a " +
                (is_gyro ? "gyroscope unit (expected count, rad/s or deg/s)"
                         : "accelerometer unit (expected count, m/s^2 or g)"));
  const OutputUnit want = is_gyro ? OutputUnit::kRadPerSecond : OutputUnit::kMetersPerSecond2;
  if (t.output_unit != want)
    return fail(field + ".output_unit: expected " + to_string(want) + ", got " + to_string(t.output_unit));
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t.model.T(i, i) - 1.0) > kDiagTolerance)
      return fail(field + ".T: diagonal must be 1 (T is the misalignment, scale lives in K), got T[" +
                  std::to_string(i) + "][" + std::to_string(i) + "] = " + std::to_string(t.model.T(i, i)));
    if (t.model.K(i) == 0.0) return fail(field + ".K: scale K[" + std::to_string(i) + "] is 0 (expected nonzero)");
  }
  if (Status p = check_physics(t, is_gyro, field); !p) return p;
  const Eigen::Matrix3d tk = t.model.T * t.model.K.asDiagonal();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(tk);
  // A copy: a reference into the SVD trips g++ 12's -Wmaybe-uninitialized.
  const Eigen::Vector3d sv = svd.singularValues();  // NOLINT(performance-unnecessary-copy-initialization)
  const double cond = sv(2) > 0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
  if (!(cond < kMaxCondition))
    return fail(text::format("%s.T: T K is singular or ill-conditioned (condition number %g, expected < %g)",
                             field.c_str(), cond, kMaxCondition));
  return {};
}

Status save_calibration(const std::string& path, const CalibrationFile& file) {
  if (!file.acc && !file.gyr)
    return fail(path + ": nothing to save: neither accelerometer nor gyroscope calibration present");
  if (file.acc)
    if (const Status v = validate_triad(*file.acc, false, "accelerometer"); !v)
      return fail(path + ": not saved: " + v.error().message);
  if (file.gyr)
    if (const Status v = validate_triad(*file.gyr, true, "gyroscope"); !v)
      return fail(path + ": not saved: " + v.error().message);
  YAML::Emitter e;
  e << YAML::Comment(
      "imurt calibration file (docs/formats.md). a = T K (raw - b): T misalignment (unit diagonal), "
      "K scale (output units per raw unit), b bias (raw units)");
  e << YAML::BeginMap;
  e << YAML::Key << "imurt_calibration" << YAML::Value << file.version;
  e << YAML::Key << "convention" << YAML::Value << kConvention;
  e << YAML::Key << "date" << YAML::Value << (file.date.empty() ? utc_now_iso8601() : file.date);
  e << YAML::Key << "device" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "model" << YAML::Value << file.device.model;
  e << YAML::Key << "serial" << YAML::Value << file.device.serial;
  e << YAML::Key << "firmware" << YAML::Value << file.device.firmware;
  e << YAML::EndMap;
  e << YAML::Key << "method" << YAML::Value << file.method;
  e << YAML::Key << "settings" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : file.settings) e << YAML::Key << k << YAML::Value << v;
  e << YAML::EndMap;
  if (file.acc) {
    e << YAML::Key << "accelerometer" << YAML::Value;
    emit_triad(e, *file.acc);
  }
  if (file.gyr) {
    e << YAML::Key << "gyroscope" << YAML::Value;
    emit_triad(e, *file.gyr);
  }
  e << YAML::Key << "warnings" << YAML::Value << YAML::BeginSeq;
  for (const auto& w : file.warnings) e << w;
  e << YAML::EndSeq;
  e << YAML::EndMap;
  if (!e.good()) return fail(path + ": YAML emitter error: " + e.GetLastError());
  // A temporary renamed onto the path (output::OutputFile): a reader (the daemon) never sees a half-written file,
  // and a failed write leaves the old calibration as it was.
  return output::write_file(path, std::string(e.c_str()) + "\n");
}

Expected<CalibrationFile> load_calibration_file(const std::string& path) {
  auto y = text::YamlReader::load_file(path);
  if (!y) return fail(std::move(y).error());
  try {
    return read_file(*y);
  } catch (const std::exception& ex) {  // defensive: yaml-cpp throws on odd node shapes
    return fail(path + ": malformed calibration file: " + ex.what());
  }
}

Expected<corrector::ImuCalibration> to_imu_calibration(const CalibrationFile& file) {
  corrector::ImuCalibration cal;
  auto convert = [](const std::optional<TriadCalibration>& t, const char* field, corrector::TriadModel& out) -> Status {
    if (!t) return {};  // identity
    double si_per_raw = 1.0;
    switch (t->raw_unit) {
      case RawUnit::kCount:
        return fail(std::string(field) +
                    ".raw_unit: 'count' (sensor counts of unknown scale) cannot feed the corrector, whose input is SI "
                    "(expected m/s^2, g, rad/s or deg/s)");
      case RawUnit::kG:
        si_per_raw = kStandardGravity;
        break;
      case RawUnit::kDegPerSecond:
        si_per_raw = kDegToRad;
        break;
      default:
        break;
    }
    // raw_si = raw * s  =>  a = T K (raw - b) = T (K / s) (raw_si - s b)
    out.T = t->model.T;
    out.K = t->model.K / si_per_raw;
    out.b = t->model.b * si_per_raw;
    return {};
  };
  if (Status s = convert(file.acc, "accelerometer", cal.acc); !s) return fail(std::move(s).error());
  if (Status s = convert(file.gyr, "gyroscope", cal.gyr); !s) return fail(std::move(s).error());
  return cal;
}

Expected<corrector::ImuCalibration> load_calibration(const std::string& path) {
  const auto f = load_calibration_file(path);
  if (!f) return fail(f.error());
  auto cal = to_imu_calibration(*f);
  if (!cal) return fail(path + ": " + cal.error().message);
  return cal;
}

Status save_imu_tk_calib(const std::string& path, const corrector::TriadModel& model) {
  if (!model.T.allFinite() || !model.K.allFinite() || !model.b.allFinite())
    return fail(path + ": not saved: T, K or b holds NaN or inf");
  auto out = output::OutputFile::open(path);
  if (!out) return fail(out.error());
  std::FILE* f = out->file();
  // imu_tk's layout: T rows, blank line, scale matrix rows, blank line, bias one per line, blank line.
  for (int r = 0; r < 3; ++r) std::fprintf(f, "%.17g %.17g %.17g\n", model.T(r, 0), model.T(r, 1), model.T(r, 2));
  std::fprintf(f, "\n");
  for (int r = 0; r < 3; ++r)
    std::fprintf(f, "%.17g %.17g %.17g\n", r == 0 ? model.K(0) : 0.0, r == 1 ? model.K(1) : 0.0,
                 r == 2 ? model.K(2) : 0.0);
  std::fprintf(f, "\n");
  for (int r = 0; r < 3; ++r) std::fprintf(f, "%.17g\n", model.b(r));
  std::fprintf(f, "\n");
  return out->commit();
}

Expected<corrector::TriadModel> load_imu_tk_calib(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot open for reading: " + std::strerror(errno), errno);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  double v[21];
  int n = 0, line = 1;
  const char* p = text.data();
  const char* end = p + text.size();
  static const char* kWhat[3] = {"misalignment matrix T", "scale matrix K", "bias vector b"};
  auto part = [](int i) { return i < 9 ? 0 : i < 18 ? 1 : 2; };
  while (p < end) {
    if (*p == '\n') {
      ++line;
      ++p;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(*p))) {
      ++p;
      continue;
    }
    const char* tok = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (n >= 21) {
      return fail(path + ":" + std::to_string(line) + ": unexpected extra value '" + std::string(tok, p) +
                  "' (expected exactly 21 numbers: 3x3 T, 3x3 scale, 3x1 bias)");
    }
    if (*tok == '+') ++tok;  // from_chars rejects a leading '+'
    double x = 0;
    const auto r = std::from_chars(tok, p, x);
    if (r.ec != std::errc{} || r.ptr != p || !std::isfinite(x)) {
      return fail(path + ":" + std::to_string(line) + ": expected a finite number in the " + kWhat[part(n)] +
                  ", got '" + std::string(tok, p) + "'");
    }
    v[n++] = x;
  }
  if (n != 21) {
    return fail(path + ": expected 21 numbers (3x3 T, 3x3 scale, 3x1 bias), found " + std::to_string(n) +
                " (the file ends in the " + kWhat[part(n)] + ")");
  }
  corrector::TriadModel m;
  for (int r = 0; r < 3; ++r)
    for (int cc = 0; cc < 3; ++cc) {
      m.T(r, cc) = v[3 * r + cc];
      const double k = v[9 + 3 * r + cc];
      if (r == cc) {
        m.K(r) = k;
      } else if (k != 0.0) {
        return fail(path + ": scale matrix element (" + std::to_string(r + 1) + "," + std::to_string(cc + 1) + ") is " +
                    std::to_string(k) + ": expected a diagonal scale matrix");
      }
    }
  for (int r = 0; r < 3; ++r) m.b(r) = v[18 + r];
  TriadCalibration t{m, RawUnit::kCount, OutputUnit::kMetersPerSecond2, std::nullopt, std::nullopt, std::nullopt};
  if (const Status s = validate_triad(t, false, "imu_tk"); !s) return fail(path + ": " + s.error().message);
  return m;
}

}  // namespace imurt::calib_file
