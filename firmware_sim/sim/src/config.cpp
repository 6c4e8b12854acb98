// YAML <-> SimConfig. Strict: unknown keys and wrong types are errors naming the key path.
#include "imurt/sim/config.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/LU>

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace imurt::sim {

const char* profile_name(ProfileType p) noexcept {
  switch (p) {
    case ProfileType::kStatic: return "static";
    case ProfileType::kSixFace: return "six-face";
    case ProfileType::kMultiPose: return "multi-pose";
    case ProfileType::kTurntable: return "turntable";
  }
  return "?";
}

bool parse_profile(const std::string& name, ProfileType& out) noexcept {
  for (auto p : {ProfileType::kStatic, ProfileType::kSixFace, ProfileType::kMultiPose, ProfileType::kTurntable}) {
    if (name == profile_name(p)) {
      out = p;
      return true;
    }
  }
  return false;
}

SimConfig default_config() {
  SimConfig c;
  // IG1 datasheet-class figures (docs/simulator.md).
  c.acc.noise_density = 9.1e-3;
  c.acc.random_walk = 1.98e-4;
  c.gyr.noise_density = 2.35e-4;
  c.gyr.random_walk = 9.5e-6;
  // Accelerometer: upper-triangular T (calibration-notes.md section 1), per-mille scale errors, ~0.1 m/s^2 bias.
  c.acc.T << 1, -0.0021, 0.0034, 0, 1, -0.0017, 0, 0, 1;
  c.acc.K << 1.0042, 0.9968, 1.0021;
  c.acc.b << 0.052, -0.081, 0.118;
  // Gyroscope: full T, small scale errors, a few mrad/s of bias.
  c.gyr.T << 1, -0.0031, 0.0022, 0.0012, 1, -0.0041, -0.0023, 0.0032, 1;
  c.gyr.K << 0.9981, 1.0032, 1.0011;
  c.gyr.b << 0.0042, -0.0031, 0.0023;
  return c;
}

namespace {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string& key, const std::string& what) { throw ConfigError(key + ": " + what); }


double get_double(const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) fail(key, "expected a number");
  const std::string& s = n.Scalar();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    fail(key, "expected a number, got '" + s + "'");
  return v;
}

std::uint64_t get_uint(const YAML::Node& n, const std::string& key, std::uint64_t max) {
  if (!n.IsScalar()) fail(key, "expected an unsigned integer");
  const std::string& s = n.Scalar();
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 0);  // base 0: 0x... allowed for masks
  if (s.empty() || s[0] == '-' || end != s.c_str() + s.size() || errno == ERANGE || v > max)
    fail(key, "expected an unsigned integer <= " + std::to_string(max) + ", got '" + s + "'");
  return v;
}

bool get_bool(const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) fail(key, "expected true or false");
  const std::string& s = n.Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  fail(key, "expected true or false, got '" + s + "'");
}

std::string get_string(const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) fail(key, "expected a string");
  return n.Scalar();
}

Eigen::Vector3d get_vec3(const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) fail(key, "expected a sequence of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = get_double(n[static_cast<std::size_t>(i)], key + "[" + std::to_string(i) + "]");
  return v;
}

Eigen::Matrix3d get_mat3(const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) fail(key, "expected 3 rows of 3 numbers (row-major)");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) m.row(r) = get_vec3(n[static_cast<std::size_t>(r)], key + "[" + std::to_string(r) + "]");
  return m;
}

void require_map(const YAML::Node& n, const std::string& key) {
  if (!n.IsMap()) fail(key, "expected a mapping");
}

std::string join(const std::string& prefix, const std::string& k) { return prefix.empty() ? k : prefix + "." + k; }

void apply_triad(const YAML::Node& node, TriadConfig& t, const std::string& p) {
  require_map(node, p);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = join(p, k);
    const YAML::Node& v = kv.second;
    if (k == "T") t.T = get_mat3(v, key);
    else if (k == "K") t.K = get_vec3(v, key);
    else if (k == "b") t.b = get_vec3(v, key);
    else if (k == "noise_density") t.noise_density = get_double(v, key);
    else if (k == "random_walk") t.random_walk = get_double(v, key);
    else if (k == "quantization") t.quantization = get_double(v, key);
    else if (k == "temp_coeff") t.temp_coeff = get_vec3(v, key);
    else if (k == "bias_instability") {
      if (!v.IsSequence()) fail(key, "expected a sequence of {B, tau}");
      t.bias_instability.clear();
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string ik = key + "[" + std::to_string(i) + "]";
        require_map(v[i], ik);
        GaussMarkov gm;
        for (const auto& e : v[i]) {
          const std::string ek = e.first.as<std::string>();
          if (ek == "B") gm.B = get_double(e.second, join(ik, ek));
          else if (ek == "tau") gm.tau = get_double(e.second, join(ik, ek));
          else fail(join(ik, ek), "unknown key (expected B, tau)");
        }
        t.bias_instability.push_back(gm);
      }
    } else {
      fail(key, "unknown key");
    }
  }
}

void apply_profile(const YAML::Node& node, ProfileConfig& pc, const std::string& p) {
  require_map(node, p);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = join(p, k);
    const YAML::Node& v = kv.second;
    if (k == "type") {
      const std::string s = get_string(v, key);
      if (!parse_profile(s, pc.type)) fail(key, "expected static, six-face, multi-pose or turntable, got '" + s + "'");
    } else if (k == "initial_static_s") pc.initial_static_s = get_double(v, key);
    else if (k == "face_hold_s") pc.face_hold_s = get_double(v, key);
    else if (k == "face_cycles")
      pc.face_cycles = static_cast<int>(get_uint(v, key, 100000));
    else if (k == "rotation_s") pc.rotation_s = get_double(v, key);
    else if (k == "poses") pc.poses = static_cast<int>(get_uint(v, key, 100000));
    else if (k == "hold_min_s") pc.hold_min_s = get_double(v, key);
    else if (k == "hold_max_s") pc.hold_max_s = get_double(v, key);
    else if (k == "move_min_s") pc.move_min_s = get_double(v, key);
    else if (k == "move_max_s") pc.move_max_s = get_double(v, key);
    else if (k == "turntable_rates") pc.turntable_rates = get_vec3(v, key);
    else if (k == "spin_s") pc.spin_s = get_double(v, key);
    else if (k == "ramp_s") pc.ramp_s = get_double(v, key);
    else if (k == "rest_s") pc.rest_s = get_double(v, key);
    else fail(key, "unknown key");
  }
}

void apply_temperature(const YAML::Node& node, TemperatureConfig& t, const std::string& p) {
  require_map(node, p);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = join(p, k);
    if (k == "start_c") t.start_c = get_double(kv.second, key);
    else if (k == "end_c") t.end_c = get_double(kv.second, key);
    else if (k == "time_constant_s") t.time_constant_s = get_double(kv.second, key);
    else if (k == "ref_c") t.ref_c = get_double(kv.second, key);
    else fail(key, "unknown key");
  }
}

void apply_device(const YAML::Node& node, DeviceConfig& d, const std::string& p) {
  require_map(node, p);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = join(p, k);
    const YAML::Node& v = kv.second;
    if (k == "sensor_id") d.sensor_id = static_cast<std::uint16_t>(get_uint(v, key, 0xFFFF));
    else if (k == "transmit_mask") d.transmit_mask = static_cast<std::uint32_t>(get_uint(v, key, 0x1FFFF));
    else if (k == "precision") {
      const auto bits = get_uint(v, key, 64);
      if (bits != 16 && bits != 32) fail(key, "expected 16 or 32");
      d.precision32 = bits == 32;
    } else if (k == "radians") d.radians = get_bool(v, key);
    else if (k == "acc_range_g") d.acc_range_g = static_cast<std::uint32_t>(get_uint(v, key, 0xFFFFFFFF));
    else if (k == "gyr_range_dps") d.gyr_range_dps = static_cast<std::uint32_t>(get_uint(v, key, 0xFFFFFFFF));
    else if (k == "uart_baud") d.uart_baud = static_cast<std::uint32_t>(get_uint(v, key, 0xFFFFFFFF));
    else if (k == "start_ticks") d.start_ticks = static_cast<std::uint32_t>(get_uint(v, key, 0xFFFFFFFF));
    else if (k == "start_in_command_mode") d.start_in_command_mode = get_bool(v, key);
    else if (k == "strict_command_mode") d.strict_command_mode = get_bool(v, key);
    else if (k == "legacy_host_checksum") d.legacy_host_checksum = get_bool(v, key);
    else if (k == "gyr_i_rad_scale16") d.gyr_i_rad_scale16 = static_cast<float>(get_double(v, key));
    else if (k == "valid_rates") {
      if (!v.IsSequence() || v.size() == 0) fail(key, "expected a non-empty sequence of rates (Hz)");
      d.valid_rates.clear();
      for (std::size_t i = 0; i < v.size(); ++i)
        d.valid_rates.push_back(static_cast<std::uint32_t>(get_uint(v[i], key + "[" + std::to_string(i) + "]", 100000)));
    } else if (k == "model") d.model = get_string(v, key);
    else if (k == "firmware") d.firmware = get_string(v, key);
    else if (k == "serial") d.serial = get_string(v, key);
    else if (k == "filter_version") d.filter_version = get_string(v, key);
    else if (k == "gyr_calibration_s") d.gyr_calibration_s = get_double(v, key);
    else fail(key, "unknown key");
  }
}

void apply_faults(const YAML::Node& node, FaultConfig& f, const std::string& p) {
  require_map(node, p);
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    const std::string key = join(p, k);
    const YAML::Node& v = kv.second;
    if (k == "bit_error_rate") f.bit_error_rate = get_double(v, key);
    else if (k == "drop_rate") f.drop_rate = get_double(v, key);
    else if (k == "drop_xonxoff") f.drop_xonxoff = get_bool(v, key);
    else if (k == "garbage_every_s") f.garbage_every_s = get_double(v, key);
    else if (k == "garbage_max_bytes") f.garbage_max_bytes = static_cast<int>(get_uint(v, key, 4096));
    else if (k == "stall_s") f.stall_s = get_double(v, key);
    else if (k == "stall_every_s") f.stall_every_s = get_double(v, key);
    else if (k == "disconnect_after_s") f.disconnect_after_s = get_double(v, key);
    else if (k == "reappear_after_s") f.reappear_after_s = get_double(v, key);
    else if (k == "clock_drift_ppm") f.clock_drift_ppm = get_double(v, key);
    else if (k == "affect_replies") f.affect_replies = get_bool(v, key);
    else fail(key, "unknown key");
  }
}

void apply_root(const YAML::Node& root, SimConfig& c) {
  if (root.IsNull()) return;  // empty document: defaults
  require_map(root, "<document>");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (k == "seed") c.seed = get_uint(v, k, ~0ull);
    else if (k == "rate_hz") c.rate_hz = get_double(v, k);
    else if (k == "duration_s") c.duration_s = get_double(v, k);
    else if (k == "gravity") c.gravity = get_double(v, k);
    else if (k == "profile") apply_profile(v, c.profile, k);
    else if (k == "acc") apply_triad(v, c.acc, k);
    else if (k == "gyr") apply_triad(v, c.gyr, k);
    else if (k == "temperature") apply_temperature(v, c.temperature, k);
    else if (k == "device") apply_device(v, c.device, k);
    else if (k == "faults") apply_faults(v, c.faults, k);
    else fail(k, "unknown key");
  }
}

}  // namespace

bool apply_yaml(const std::string& yaml_text, SimConfig& cfg, std::string& err, const std::string& where) {
  SimConfig work = cfg;  // all or nothing
  try {
    apply_root(YAML::Load(yaml_text), work);
  } catch (const ConfigError& e) {
    err = where + ": " + e.what();
    return false;
  } catch (const YAML::Exception& e) {
    err = where + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
          std::to_string(e.mark.column + 1) + ": " + e.msg;
    return false;
  }
  if (!validate(work, err)) {
    err = where + ": " + err;
    return false;
  }
  cfg = work;
  return true;
}

bool load_sim_config(const std::string& path, SimConfig& cfg, std::string& err) {
  std::ifstream in(path);
  if (!in) {
    err = path + ": cannot open for reading";
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  SimConfig c = default_config();
  if (!apply_yaml(ss.str(), c, err, path)) return false;
  cfg = c;
  return true;
}

namespace {
bool check_triad(const TriadConfig& t, const std::string& p, std::string& err) {
  for (int i = 0; i < 3; ++i) {
    if (t.T(i, i) != 1.0) {
      err = p + ".T: diagonal must be exactly 1 (unit-diagonal misalignment), T[" + std::to_string(i) + "][" +
            std::to_string(i) + "] is " + std::to_string(t.T(i, i));
      return false;
    }
    if (t.K(i) == 0.0) {
      err = p + ".K[" + std::to_string(i) + "]: scale must be non-zero";
      return false;
    }
  }
  if (std::abs((t.T * t.K.asDiagonal()).determinant()) < 1e-9) {
    err = p + ": T K is singular";
    return false;
  }
  if (t.noise_density < 0 || t.random_walk < 0 || t.quantization < 0) {
    err = p + ": noise_density, random_walk and quantization must be >= 0";
    return false;
  }
  for (std::size_t i = 0; i < t.bias_instability.size(); ++i) {
    if (t.bias_instability[i].B < 0 || t.bias_instability[i].tau <= 0) {
      err = p + ".bias_instability[" + std::to_string(i) + "]: need B >= 0 and tau > 0";
      return false;
    }
  }
  return true;
}
}  // namespace

bool validate(const SimConfig& c, std::string& err) {
  if (!(c.rate_hz > 0 && c.rate_hz <= 10000)) return err = "rate_hz: must be in (0, 10000]", false;
  if (!(c.gravity > 0)) return err = "gravity: must be > 0", false;
  const ProfileConfig& p = c.profile;
  if (p.initial_static_s < 0 || p.face_hold_s <= 0 || p.rotation_s <= 0 || p.hold_min_s <= 0 ||
      p.hold_max_s < p.hold_min_s || p.move_min_s <= 0 || p.move_max_s < p.move_min_s || p.spin_s <= 0 ||
      p.ramp_s <= 0 || p.rest_s < 0)
    return err = "profile: durations must be positive (and max >= min)", false;
  if (p.face_cycles < 1) return err = "profile.face_cycles: must be >= 1", false;
  if (!check_triad(c.acc, "acc", err) || !check_triad(c.gyr, "gyr", err)) return false;
  if (!(c.temperature.time_constant_s > 0)) return err = "temperature.time_constant_s: must be > 0", false;
  const DeviceConfig& d = c.device;
  if (d.acc_range_g != 2 && d.acc_range_g != 4 && d.acc_range_g != 8 && d.acc_range_g != 16)
    return err = "device.acc_range_g: expected 2, 4, 8 or 16", false;
  if (d.gyr_range_dps != 400 && d.gyr_range_dps != 1000 && d.gyr_range_dps != 2000)
    return err = "device.gyr_range_dps: expected 400, 1000 or 2000", false;
  if (!(d.gyr_i_rad_scale16 > 0)) return err = "device.gyr_i_rad_scale16: must be > 0", false;
  for (const auto* s : {&d.model, &d.firmware, &d.serial, &d.filter_version})
    if (s->size() > 24) return err = "device: model/firmware/serial/filter_version strings are at most 24 chars", false;
  const FaultConfig& f = c.faults;
  if (f.bit_error_rate < 0 || f.bit_error_rate > 1 || f.drop_rate < 0 || f.drop_rate > 1)
    return err = "faults: bit_error_rate and drop_rate must be in [0, 1]", false;
  if (f.garbage_every_s < 0 || f.stall_s < 0 || f.stall_every_s < 0 || f.disconnect_after_s < 0 ||
      f.reappear_after_s < 0)
    return err = "faults: times must be >= 0", false;
  if (f.stall_s > 0 && f.stall_every_s <= f.stall_s)
    return err = "faults.stall_every_s: must be > stall_s when stalls are on", false;
  if (f.garbage_max_bytes < 1) return err = "faults.garbage_max_bytes: must be >= 1", false;
  if (std::abs(f.clock_drift_ppm) > 1e5) return err = "faults.clock_drift_ppm: must be within +-100000", false;
  return true;
}

namespace {
// Shortest text that reads back to the same double (yaml-cpp's fixed precision prints 0.0021 as 0.0020999...).
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << YAML::Flow << YAML::BeginSeq << num(v(0)) << num(v(1)) << num(v(2)) << YAML::EndSeq;
}
void emit_triad(YAML::Emitter& e, const char* name, const TriadConfig& t, const char* unit) {
  e << YAML::Key << name << YAML::Comment(unit) << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "T" << YAML::Value << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) emit_vec(e, t.T.row(r).transpose());
  e << YAML::EndSeq;
  e << YAML::Key << "K" << YAML::Value;
  emit_vec(e, t.K);
  e << YAML::Key << "b" << YAML::Value;
  emit_vec(e, t.b);
  e << YAML::Key << "noise_density" << YAML::Value << num(t.noise_density);
  e << YAML::Key << "random_walk" << YAML::Value << num(t.random_walk);
  e << YAML::Key << "bias_instability" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const auto& gm : t.bias_instability)
    e << YAML::BeginMap << YAML::Key << "B" << YAML::Value << num(gm.B) << YAML::Key << "tau" << YAML::Value
      << num(gm.tau) << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "quantization" << YAML::Value << num(t.quantization);
  e << YAML::Key << "temp_coeff" << YAML::Value;
  emit_vec(e, t.temp_coeff);
  e << YAML::EndMap;
}
}  // namespace

std::string to_yaml(const SimConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "seed" << YAML::Value << c.seed;
  e << YAML::Key << "rate_hz" << YAML::Value << num(c.rate_hz);
  e << YAML::Key << "duration_s" << YAML::Value << num(c.duration_s);
  e << YAML::Key << "gravity" << YAML::Value << num(c.gravity);
  const ProfileConfig& p = c.profile;
  e << YAML::Key << "profile" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << profile_name(p.type);
  e << YAML::Key << "initial_static_s" << YAML::Value << num(p.initial_static_s);
  e << YAML::Key << "face_hold_s" << YAML::Value << num(p.face_hold_s);
  e << YAML::Key << "face_cycles" << YAML::Value << p.face_cycles;
  e << YAML::Key << "rotation_s" << YAML::Value << num(p.rotation_s);
  e << YAML::Key << "poses" << YAML::Value << p.poses;
  e << YAML::Key << "hold_min_s" << YAML::Value << num(p.hold_min_s);
  e << YAML::Key << "hold_max_s" << YAML::Value << num(p.hold_max_s);
  e << YAML::Key << "move_min_s" << YAML::Value << num(p.move_min_s);
  e << YAML::Key << "move_max_s" << YAML::Value << num(p.move_max_s);
  e << YAML::Key << "turntable_rates" << YAML::Value;
  emit_vec(e, p.turntable_rates);
  e << YAML::Key << "spin_s" << YAML::Value << num(p.spin_s);
  e << YAML::Key << "ramp_s" << YAML::Value << num(p.ramp_s);
  e << YAML::Key << "rest_s" << YAML::Value << num(p.rest_s);
  e << YAML::EndMap;
  emit_triad(e, "acc", c.acc, "m/s^2; N m/s^2/sqrt(Hz); K m/s^3/sqrt(Hz)");
  emit_triad(e, "gyr", c.gyr, "rad/s; N rad/s/sqrt(Hz); K rad/s^2/sqrt(Hz)");
  e << YAML::Key << "temperature" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "start_c" << YAML::Value << num(c.temperature.start_c);
  e << YAML::Key << "end_c" << YAML::Value << num(c.temperature.end_c);
  e << YAML::Key << "time_constant_s" << YAML::Value << num(c.temperature.time_constant_s);
  e << YAML::Key << "ref_c" << YAML::Value << num(c.temperature.ref_c);
  e << YAML::EndMap;
  const DeviceConfig& d = c.device;
  char mask[16];
  std::snprintf(mask, sizeof mask, "0x%05X", d.transmit_mask);
  e << YAML::Key << "device" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "sensor_id" << YAML::Value << d.sensor_id;
  e << YAML::Key << "transmit_mask" << YAML::Value << mask;
  e << YAML::Key << "precision" << YAML::Value << (d.precision32 ? 32 : 16);
  e << YAML::Key << "radians" << YAML::Value << d.radians;
  e << YAML::Key << "acc_range_g" << YAML::Value << d.acc_range_g;
  e << YAML::Key << "gyr_range_dps" << YAML::Value << d.gyr_range_dps;
  e << YAML::Key << "uart_baud" << YAML::Value << d.uart_baud;
  e << YAML::Key << "start_ticks" << YAML::Value << d.start_ticks;
  e << YAML::Key << "start_in_command_mode" << YAML::Value << d.start_in_command_mode;
  e << YAML::Key << "strict_command_mode" << YAML::Value << d.strict_command_mode;
  e << YAML::Key << "legacy_host_checksum" << YAML::Value << d.legacy_host_checksum;
  e << YAML::Key << "gyr_i_rad_scale16" << YAML::Value << num(static_cast<double>(d.gyr_i_rad_scale16));
  e << YAML::Key << "valid_rates" << YAML::Value << YAML::Flow << d.valid_rates;
  e << YAML::Key << "model" << YAML::Value << YAML::DoubleQuoted << d.model;
  e << YAML::Key << "firmware" << YAML::Value << YAML::DoubleQuoted << d.firmware;
  e << YAML::Key << "serial" << YAML::Value << YAML::DoubleQuoted << d.serial;
  e << YAML::Key << "filter_version" << YAML::Value << YAML::DoubleQuoted << d.filter_version;
  e << YAML::Key << "gyr_calibration_s" << YAML::Value << num(d.gyr_calibration_s);
  e << YAML::EndMap;
  const FaultConfig& f = c.faults;
  e << YAML::Key << "faults" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "bit_error_rate" << YAML::Value << num(f.bit_error_rate);
  e << YAML::Key << "drop_rate" << YAML::Value << num(f.drop_rate);
  e << YAML::Key << "drop_xonxoff" << YAML::Value << f.drop_xonxoff;
  e << YAML::Key << "garbage_every_s" << YAML::Value << num(f.garbage_every_s);
  e << YAML::Key << "garbage_max_bytes" << YAML::Value << f.garbage_max_bytes;
  e << YAML::Key << "stall_s" << YAML::Value << num(f.stall_s);
  e << YAML::Key << "stall_every_s" << YAML::Value << num(f.stall_every_s);
  e << YAML::Key << "disconnect_after_s" << YAML::Value << num(f.disconnect_after_s);
  e << YAML::Key << "reappear_after_s" << YAML::Value << num(f.reappear_after_s);
  e << YAML::Key << "clock_drift_ppm" << YAML::Value << num(f.clock_drift_ppm);
  e << YAML::Key << "affect_replies" << YAML::Value << f.affect_replies;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace imurt::sim
