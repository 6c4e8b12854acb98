// Calibration YAML and imu_tk .calib reading/writing. Every failure returns an error naming the file, the field and
// (from yaml-cpp marks) the line; yaml-cpp exceptions never escape.
#include "imurt/calib_file/calib_file.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/SVD>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace imurt::calib_file {
namespace {

constexpr const char* kConvention = "a = T K (raw - b)";
constexpr double kMaxCondition = 1e8;     // beyond this T K is numerically singular for a corrector
constexpr double kDiagTolerance = 1e-12;  // T's diagonal is a convention, not an estimate: it must be 1

std::string mark_str(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  if (m.line < 0) return {};
  return " (line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1) + ")";
}

// Parsing context: file path and the first error seen.
struct Ctx {
  const std::string& path;
  std::string& error;
  bool fail(const std::string& field, const YAML::Node& where, const std::string& what) {
    error = path + ": field '" + field + "'" + mark_str(where) + ": " + what;
    return false;
  }
  bool fail_missing(const std::string& field, const YAML::Node& parent, const std::string& what) {
    error = path + ": missing field '" + field + "'" + mark_str(parent) + ": expected " + what;
    return false;
  }
};

bool get_double(Ctx& c, const YAML::Node& n, const std::string& field, double& out) {
  if (!n.IsScalar()) return c.fail(field, n, "expected a number");
  try {
    out = n.as<double>();
  } catch (const YAML::Exception&) {
    return c.fail(field, n, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(out)) return c.fail(field, n, "expected a finite number, got '" + n.Scalar() + "'");
  return true;
}

bool get_string(Ctx& c, const YAML::Node& n, const std::string& field, std::string& out) {
  if (!n.IsScalar()) return c.fail(field, n, "expected a string");
  out = n.Scalar();
  return true;
}

bool get_vec3(Ctx& c, const YAML::Node& n, const std::string& field, Eigen::Vector3d& out) {
  if (!n.IsSequence() || n.size() != 3)
    return c.fail(field, n,
                  "expected a sequence of 3 numbers" +
                      (n.IsSequence() ? ", got " + std::to_string(n.size()) + " elements" : std::string{}));
  for (std::size_t i = 0; i < 3; ++i)
    if (!get_double(c, n[i], field + "[" + std::to_string(i) + "]", out(static_cast<Eigen::Index>(i)))) return false;
  return true;
}

bool get_mat3(Ctx& c, const YAML::Node& n, const std::string& field, Eigen::Matrix3d& out) {
  if (!n.IsSequence() || n.size() != 3)
    return c.fail(field, n,
                  "expected 3 rows of 3 numbers" +
                      (n.IsSequence() ? ", got " + std::to_string(n.size()) + " rows" : std::string{}));
  for (std::size_t r = 0; r < 3; ++r) {
    Eigen::Vector3d row;
    if (!get_vec3(c, n[r], field + "[" + std::to_string(r) + "]", row)) return false;
    out.row(static_cast<Eigen::Index>(r)) = row.transpose();
  }
  return true;
}

bool check_keys(Ctx& c, const YAML::Node& map, const std::string& field, const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      return c.fail(field.empty() ? key : field + "." + key, kv.first, "unknown field (expected one of: " + list + ")");
    }
  }
  return true;
}

bool parse_triad(Ctx& c, const YAML::Node& n, const std::string& field, bool is_gyro, TriadCalibration& t) {
  if (!n.IsMap()) return c.fail(field, n, "expected a map with raw_unit, output_unit, T, K, b");
  if (!check_keys(c, n, field, {"raw_unit", "output_unit", "T", "K", "b", "std", "residuals", "condition_number"}))
    return false;
  for (const char* req : {"raw_unit", "output_unit", "T", "K", "b"})
    if (!n[req]) return c.fail_missing(field + "." + req, n, req[0] == 'T' ? "3x3 matrix" : "value");
  std::string s;
  if (!get_string(c, n["raw_unit"], field + ".raw_unit", s)) return false;
  const auto ru = parse_raw_unit(s);
  if (!ru)
    return c.fail(field + ".raw_unit", n["raw_unit"],
                  "unknown unit '" + s + "' (expected count, m/s^2, g, rad/s or deg/s)");
  t.raw_unit = *ru;
  if (!get_string(c, n["output_unit"], field + ".output_unit", s)) return false;
  const auto ou = parse_output_unit(s);
  if (!ou)
    return c.fail(field + ".output_unit", n["output_unit"], "unknown unit '" + s + "' (expected m/s^2 or rad/s)");
  t.output_unit = *ou;
  if (!get_mat3(c, n["T"], field + ".T", t.model.T)) return false;
  if (!get_vec3(c, n["K"], field + ".K", t.model.K)) return false;
  if (!get_vec3(c, n["b"], field + ".b", t.model.b)) return false;
  if (const YAML::Node sd = n["std"]) {
    if (!sd.IsMap()) return c.fail(field + ".std", sd, "expected a map with T, K, b");
    if (!check_keys(c, sd, field + ".std", {"T", "K", "b"})) return false;
    TriadStd st;
    for (const char* req : {"T", "K", "b"})
      if (!sd[req]) return c.fail_missing(field + ".std." + req, sd, "standard deviations");
    if (!get_mat3(c, sd["T"], field + ".std.T", st.T) || !get_vec3(c, sd["K"], field + ".std.K", st.K) ||
        !get_vec3(c, sd["b"], field + ".std.b", st.b))
      return false;
    if ((st.T.array() < 0).any() || (st.K.array() < 0).any() || (st.b.array() < 0).any())
      return c.fail(field + ".std", sd, "standard deviations must be >= 0");
    t.std = st;
  }
  if (const YAML::Node r = n["residuals"]) {
    if (!r.IsMap()) return c.fail(field + ".residuals", r, "expected a map");
    if (!check_keys(c, r, field + ".residuals", {"unit", "count", "rms", "max_abs", "final_cost", "per_pose_rms"}))
      return false;
    ResidualStats rs;
    if (r["unit"] && !get_string(c, r["unit"], field + ".residuals.unit", rs.unit)) return false;
    if (r["count"]) {
      double v = 0;
      if (!get_double(c, r["count"], field + ".residuals.count", v)) return false;
      if (v < 0 || v != std::floor(v))
        return c.fail(field + ".residuals.count", r["count"], "expected an integer >= 0");
      rs.count = static_cast<std::uint64_t>(v);
    }
    if (r["rms"] && !get_double(c, r["rms"], field + ".residuals.rms", rs.rms)) return false;
    if (r["max_abs"] && !get_double(c, r["max_abs"], field + ".residuals.max_abs", rs.max_abs)) return false;
    if (r["final_cost"] && !get_double(c, r["final_cost"], field + ".residuals.final_cost", rs.final_cost))
      return false;
    if (const YAML::Node p = r["per_pose_rms"]) {
      if (!p.IsSequence()) return c.fail(field + ".residuals.per_pose_rms", p, "expected a sequence of numbers");
      for (std::size_t i = 0; i < p.size(); ++i) {
        double v = 0;
        if (!get_double(c, p[i], field + ".residuals.per_pose_rms[" + std::to_string(i) + "]", v)) return false;
        rs.per_pose_rms.push_back(v);
      }
    }
    t.residuals = rs;
  }
  if (const YAML::Node cn = n["condition_number"]) {
    double v = 0;
    if (!get_double(c, cn, field + ".condition_number", v)) return false;
    t.condition_number = v;
  }
  std::string verr;
  if (!validate_triad(t, is_gyro, field, verr)) {
    c.error = c.path + ": " + verr + mark_str(n);
    return false;
  }
  return true;
}

// Shortest text that reads back as the same double (std::to_chars), so files stay readable and round-trip exactly.
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  // YAML 1.1 readers (PyYAML) take "1e-05" for a string: give exponent forms a mantissa dot ("1.0e-05").
  const auto e = s.find('e');
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << YAML::Flow << YAML::BeginSeq << num(v(0)) << num(v(1)) << num(v(2)) << YAML::EndSeq;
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
    e << YAML::Key << "rms" << YAML::Value << num(r.rms);
    e << YAML::Key << "max_abs" << YAML::Value << num(r.max_abs);
    e << YAML::Key << "final_cost" << YAML::Value << num(r.final_cost);
    e << YAML::Key << "per_pose_rms" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double v : r.per_pose_rms) e << num(v);
    e << YAML::EndSeq;
    e << YAML::EndMap;
  }
  if (t.condition_number) e << YAML::Key << "condition_number" << YAML::Value << num(*t.condition_number);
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

}  // namespace

const char* to_string(RawUnit u) noexcept {
  switch (u) {
    case RawUnit::kCount:
      return "count";
    case RawUnit::kMetersPerSecond2:
      return "m/s^2";
    case RawUnit::kG:
      return "g";
    case RawUnit::kRadPerSecond:
      return "rad/s";
    case RawUnit::kDegPerSecond:
      return "deg/s";
  }
  return "?";
}
const char* to_string(OutputUnit u) noexcept {
  return u == OutputUnit::kMetersPerSecond2 ? "m/s^2" : "rad/s";
}

std::optional<RawUnit> parse_raw_unit(const std::string& s) noexcept {
  if (s == "count") return RawUnit::kCount;
  if (s == "m/s^2") return RawUnit::kMetersPerSecond2;
  if (s == "g") return RawUnit::kG;
  if (s == "rad/s") return RawUnit::kRadPerSecond;
  if (s == "deg/s") return RawUnit::kDegPerSecond;
  return std::nullopt;
}
std::optional<OutputUnit> parse_output_unit(const std::string& s) noexcept {
  if (s == "m/s^2") return OutputUnit::kMetersPerSecond2;
  if (s == "rad/s") return OutputUnit::kRadPerSecond;
  return std::nullopt;
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool validate_triad(const TriadCalibration& t, bool is_gyro, const std::string& field, std::string& error) {
  if (!all_finite(t)) {
    error = "field '" + field + "': expected finite numbers, found NaN or inf";
    return false;
  }
  const bool raw_ok = is_gyro ? (t.raw_unit == RawUnit::kCount || t.raw_unit == RawUnit::kRadPerSecond ||
                                 t.raw_unit == RawUnit::kDegPerSecond)
                              : (t.raw_unit == RawUnit::kCount || t.raw_unit == RawUnit::kMetersPerSecond2 ||
                                 t.raw_unit == RawUnit::kG);
  if (!raw_ok) {
    error = "field '" + field + ".raw_unit': '" + to_string(t.raw_unit) + "' is not a " +
            (is_gyro ? "gyroscope unit (expected count, rad/s or deg/s)"
                     : "accelerometer unit (expected count, m/s^2 or g)");
    return false;
  }
  const OutputUnit want = is_gyro ? OutputUnit::kRadPerSecond : OutputUnit::kMetersPerSecond2;
  if (t.output_unit != want) {
    error = "field '" + field + ".output_unit': expected " + to_string(want) + ", got " + to_string(t.output_unit);
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t.model.T(i, i) - 1.0) > kDiagTolerance) {
      error = "field '" + field + ".T': diagonal must be 1 (T is the misalignment, scale lives in K), got T[" +
              std::to_string(i) + "][" + std::to_string(i) + "] = " + std::to_string(t.model.T(i, i));
      return false;
    }
    if (t.model.K(i) == 0.0) {
      error = "field '" + field + ".K': scale K[" + std::to_string(i) + "] is 0 (expected nonzero)";
      return false;
    }
  }
  const Eigen::Matrix3d tk = t.model.T * t.model.K.asDiagonal();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(tk);
  const auto sv = svd.singularValues();
  const double cond = sv(2) > 0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
  if (!(cond < kMaxCondition)) {
    std::ostringstream os;
    os << "field '" << field << ".T': T K is singular or ill-conditioned (condition number " << cond << ", expected < "
       << kMaxCondition << ")";
    error = os.str();
    return false;
  }
  return true;
}

bool save_calibration(const std::string& path, const CalibrationFile& file, std::string& error) {
  if (!file.acc && !file.gyr) {
    error = path + ": nothing to save: neither accelerometer nor gyroscope calibration present";
    return false;
  }
  std::string verr;
  if (file.acc && !validate_triad(*file.acc, false, "accelerometer", verr)) {
    error = path + ": not saved: " + verr;
    return false;
  }
  if (file.gyr && !validate_triad(*file.gyr, true, "gyroscope", verr)) {
    error = path + ": not saved: " + verr;
    return false;
  }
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
  if (!e.good()) {
    error = path + ": YAML emitter error: " + e.GetLastError();
    return false;
  }
  // Write to a temporary then rename, so a reader (the daemon) never sees a half-written file.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      error = path + ": cannot open '" + tmp + "' for writing";
      return false;
    }
    out << e.c_str() << '\n';
    out.flush();
    if (!out) {
      error = path + ": write failed";
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    error = path + ": cannot rename '" + tmp + "' to it";
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

std::optional<CalibrationFile> load_calibration_file(const std::string& path, std::string& error) {
  Ctx c{path, error};
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    error = path + ": cannot open file";
    return std::nullopt;
  } catch (const YAML::Exception& ex) {
    error = path + ": not valid YAML (line " + std::to_string(ex.mark.line + 1) + ", column " +
            std::to_string(ex.mark.column + 1) + "): " + ex.msg;
    return std::nullopt;
  } catch (const std::exception& ex) {
    error = path + ": " + ex.what();
    return std::nullopt;
  }
  try {
    if (!root.IsMap()) {
      error = path + ": expected a YAML map at the top level (an imurt calibration file)";
      return std::nullopt;
    }
    if (!check_keys(c, root, "",
                    {"imurt_calibration", "convention", "date", "device", "method", "settings", "accelerometer",
                     "gyroscope", "warnings"}))
      return std::nullopt;
    CalibrationFile f;
    if (!root["imurt_calibration"]) {
      c.fail_missing("imurt_calibration", root, "the format version (1)");
      return std::nullopt;
    }
    double ver = 0;
    if (!get_double(c, root["imurt_calibration"], "imurt_calibration", ver)) return std::nullopt;
    if (ver != 1.0) {
      c.fail("imurt_calibration", root["imurt_calibration"], "unsupported version (expected 1)");
      return std::nullopt;
    }
    f.version = 1;
    if (!root["convention"]) {
      c.fail_missing("convention", root, std::string("\"") + kConvention + "\"");
      return std::nullopt;
    }
    std::string conv;
    if (!get_string(c, root["convention"], "convention", conv)) return std::nullopt;
    if (conv != kConvention) {
      c.fail("convention", root["convention"], "expected \"" + std::string(kConvention) + "\", got \"" + conv + "\"");
      return std::nullopt;
    }
    if (!root["date"]) {
      c.fail_missing("date", root, "ISO 8601 date");
      return std::nullopt;
    }
    if (!get_string(c, root["date"], "date", f.date)) return std::nullopt;
    if (!root["method"]) {
      c.fail_missing("method", root, "method name");
      return std::nullopt;
    }
    if (!get_string(c, root["method"], "method", f.method)) return std::nullopt;
    if (const YAML::Node d = root["device"]) {
      if (!d.IsMap()) {
        c.fail("device", d, "expected a map with model, serial, firmware");
        return std::nullopt;
      }
      if (!check_keys(c, d, "device", {"model", "serial", "firmware"})) return std::nullopt;
      if (d["model"] && !get_string(c, d["model"], "device.model", f.device.model)) return std::nullopt;
      if (d["serial"] && !get_string(c, d["serial"], "device.serial", f.device.serial)) return std::nullopt;
      if (d["firmware"] && !get_string(c, d["firmware"], "device.firmware", f.device.firmware)) return std::nullopt;
    }
    if (const YAML::Node s = root["settings"]) {
      if (!s.IsMap() && !s.IsNull()) {
        c.fail("settings", s, "expected a map of key: value");
        return std::nullopt;
      }
      if (s.IsMap())
        for (const auto& kv : s) {
          std::string v;
          if (!get_string(c, kv.second, "settings." + kv.first.Scalar(), v)) return std::nullopt;
          f.settings.emplace_back(kv.first.Scalar(), v);
        }
    }
    if (const YAML::Node w = root["warnings"]) {
      if (!w.IsSequence() && !w.IsNull()) {
        c.fail("warnings", w, "expected a sequence of strings");
        return std::nullopt;
      }
      if (w.IsSequence())
        for (std::size_t i = 0; i < w.size(); ++i) {
          std::string v;
          if (!get_string(c, w[i], "warnings[" + std::to_string(i) + "]", v)) return std::nullopt;
          f.warnings.push_back(v);
        }
    }
    if (!root["accelerometer"] && !root["gyroscope"]) {
      c.fail_missing("accelerometer", root, "at least one of 'accelerometer' and 'gyroscope'");
      return std::nullopt;
    }
    if (const YAML::Node a = root["accelerometer"]) {
      TriadCalibration t;
      if (!parse_triad(c, a, "accelerometer", false, t)) return std::nullopt;
      f.acc = t;
    }
    if (const YAML::Node g = root["gyroscope"]) {
      TriadCalibration t;
      if (!parse_triad(c, g, "gyroscope", true, t)) return std::nullopt;
      f.gyr = t;
    }
    return f;
  } catch (const std::exception& ex) {  // defensive: yaml-cpp throws on odd node shapes
    error = path + ": malformed calibration file: " + ex.what();
    return std::nullopt;
  }
}

std::optional<corrector::ImuCalibration> to_imu_calibration(const CalibrationFile& file, std::string& error) {
  corrector::ImuCalibration cal;
  auto convert = [&](const std::optional<TriadCalibration>& t, const char* field, corrector::TriadModel& out) {
    if (!t) return true;  // identity
    double si_per_raw = 1.0;
    switch (t->raw_unit) {
      case RawUnit::kCount:
        error = std::string("field '") + field +
                ".raw_unit': 'count' (sensor counts of unknown scale) cannot feed the corrector, whose input is SI "
                "(expected m/s^2, g, rad/s or deg/s)";
        return false;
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
    return true;
  };
  if (!convert(file.acc, "accelerometer", cal.acc) || !convert(file.gyr, "gyroscope", cal.gyr)) return std::nullopt;
  return cal;
}

std::optional<corrector::ImuCalibration> load_calibration(const std::string& path, std::string& error) {
  auto f = load_calibration_file(path, error);
  if (!f) return std::nullopt;
  std::string e;
  auto cal = to_imu_calibration(*f, e);
  if (!cal) error = path + ": " + e;
  return cal;
}

bool save_imu_tk_calib(const std::string& path, const corrector::TriadModel& model, std::string& error) {
  if (!model.T.allFinite() || !model.K.allFinite() || !model.b.allFinite()) {
    error = path + ": not saved: T, K or b holds NaN or inf";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    error = path + ": cannot open for writing";
    return false;
  }
  // imu_tk's layout: T rows, blank line, scale matrix rows, blank line, bias one per line, blank line.
  for (int r = 0; r < 3; ++r) std::fprintf(f, "%.17g %.17g %.17g\n", model.T(r, 0), model.T(r, 1), model.T(r, 2));
  std::fprintf(f, "\n");
  for (int r = 0; r < 3; ++r)
    std::fprintf(f, "%.17g %.17g %.17g\n", r == 0 ? model.K(0) : 0.0, r == 1 ? model.K(1) : 0.0,
                 r == 2 ? model.K(2) : 0.0);
  std::fprintf(f, "\n");
  for (int r = 0; r < 3; ++r) std::fprintf(f, "%.17g\n", model.b(r));
  std::fprintf(f, "\n");
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

std::optional<corrector::TriadModel> load_imu_tk_calib(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot open file";
    return std::nullopt;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  double v[21];
  int n = 0, line = 1;
  const char* p = text.data();
  const char* end = p + text.size();
  static const char* kWhat[3] = {"misalignment matrix T", "scale matrix K", "bias vector b"};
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
      error = path + ": line " + std::to_string(line) + ": unexpected extra value '" + std::string(tok, p) +
              "' (expected exactly 21 numbers: 3x3 T, 3x3 scale, 3x1 bias)";
      return std::nullopt;
    }
    if (*tok == '+') ++tok;  // from_chars rejects a leading '+'
    double x = 0;
    const auto r = std::from_chars(tok, p, x);
    if (r.ec != std::errc{} || r.ptr != p || !std::isfinite(x)) {
      error = path + ": line " + std::to_string(line) + ": expected a finite number in the " +
              kWhat[n < 9    ? 0
                    : n < 18 ? 1
                             : 2] +
              ", got '" + std::string(tok, p) + "'";
      return std::nullopt;
    }
    v[n++] = x;
  }
  if (n != 21) {
    error = path + ": expected 21 numbers (3x3 T, 3x3 scale, 3x1 bias), found " + std::to_string(n) +
            " (the file ends in the " +
            kWhat[n < 9    ? 0
                  : n < 18 ? 1
                           : 2] +
            ")";
    return std::nullopt;
  }
  corrector::TriadModel m;
  for (int r = 0; r < 3; ++r)
    for (int cc = 0; cc < 3; ++cc) {
      m.T(r, cc) = v[3 * r + cc];
      const double k = v[9 + 3 * r + cc];
      if (r == cc) {
        m.K(r) = k;
      } else if (k != 0.0) {
        error = path + ": scale matrix element (" + std::to_string(r + 1) + "," + std::to_string(cc + 1) + ") is " +
                std::to_string(k) + ": expected a diagonal scale matrix";
        return std::nullopt;
      }
    }
  for (int r = 0; r < 3; ++r) m.b(r) = v[18 + r];
  TriadCalibration t{m, RawUnit::kCount, OutputUnit::kMetersPerSecond2, std::nullopt, std::nullopt, std::nullopt};
  std::string verr;
  if (!validate_triad(t, false, "imu_tk", verr)) {
    error = path + ": " + verr;
    return std::nullopt;
  }
  return m;
}

}  // namespace imurt::calib_file
