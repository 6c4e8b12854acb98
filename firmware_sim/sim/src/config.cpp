// YAML <-> SimConfig. Strict: unknown keys and wrong types are errors naming the line, column and key path.
#include "imurt/sim/config.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <tuple>

#include "imurt/core/enum_names.hpp"
#include "imurt/sim/limits.hpp"
#include "imurt/text/yaml.hpp"

namespace imurt::sim {

namespace {
constexpr EnumNames<ProfileType, 4> kProfileNames{{{ProfileType::kStatic, "static"},
                                                   {ProfileType::kSixFace, "six-face"},
                                                   {ProfileType::kMultiPose, "multi-pose"},
                                                   {ProfileType::kTurntable, "turntable"}}};
}  // namespace

const char* profile_name(ProfileType p) noexcept {
  return enum_name(p, kProfileNames);
}

bool parse_profile(const std::string& name, ProfileType& out) noexcept {
  const auto p = parse_enum(name, kProfileNames);
  if (p) out = *p;
  return p.has_value();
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

text::YamlField vec3_field(const text::YamlReader& y, const char* name, Eigen::Vector3d& out) {
  return y.numbers_field(name, {out.data(), 3});
}

text::YamlField mat3_field(const text::YamlReader& y, const char* name, Eigen::Matrix3d& out) {
  return y.matrix_field(name, 3, 3, {out.data(), 9});
}

Status apply_gauss_markov(const text::YamlReader& y, const YAML::Node& v, const std::string& key,
                          std::vector<GaussMarkov>& out) {
  if (!v.IsSequence()) return y.fail(v, key, "expected a sequence of {B, tau}");
  out.clear();
  for (std::size_t i = 0; i < v.size(); ++i) {
    GaussMarkov gm;
    const std::string ik = text::element(key, i);
    // Both required: a term without its tau is a typo, not the default correlation time.
    text::YamlField b = y.number_field("B", gm.B, limits::kBiasInstability);
    text::YamlField tau = y.number_field("tau", gm.tau, limits::kCorrelationS);
    b.required = "a bias instability in SI units";
    tau.required = "a correlation time in s";
    if (Status s = y.read_map(v[i], ik, {b, tau}, "a map {B, tau}"); !s) return s;
    out.push_back(gm);
  }
  return {};
}

Status apply_triad(const text::YamlReader& y, const YAML::Node& node, TriadConfig& t, const std::string& p) {
  return y.read_map(
      node, p,
      {mat3_field(y, "T", t.T),
       vec3_field(y, "K", t.K),
       vec3_field(y, "b", t.b),
       y.number_field("noise_density", t.noise_density, limits::kNoise),
       y.number_field("random_walk", t.random_walk, limits::kNoise),
       {"bias_instability",
        [&](const YAML::Node& v, const std::string& key) { return apply_gauss_markov(y, v, key, t.bias_instability); }},
       y.number_field("quantization", t.quantization, limits::kQuantization),
       vec3_field(y, "temp_coeff", t.temp_coeff)},
      "a mapping");
}

Status apply_profile(const text::YamlReader& y, const YAML::Node& node, ProfileConfig& pc, const std::string& p) {
  const text::YamlField type{"type", [&](const YAML::Node& v, const std::string& key) -> Status {
                               const auto s = y.string(v, key);
                               if (!s) return fail(s.error());
                               if (!parse_profile(*s, pc.type))
                                 return y.fail(v, key,
                                               "expected static, six-face, multi-pose or turntable, got '" + *s + "'");
                               return {};
                             }};
  return y.read_map(
      node, p,
      {type, y.number_field("initial_static_s", pc.initial_static_s, limits::kRestS),
       y.number_field("face_hold_s", pc.face_hold_s, limits::kPeriodS),
       y.integer_field("face_cycles", pc.face_cycles, limits::kFaceCycles),
       y.number_field("rotation_s", pc.rotation_s, limits::kPeriodS),
       y.integer_field("poses", pc.poses, limits::kPoses),
       y.number_field("hold_min_s", pc.hold_min_s, limits::kPeriodS),
       y.number_field("hold_max_s", pc.hold_max_s, limits::kPeriodS),
       y.number_field("move_min_s", pc.move_min_s, limits::kPeriodS),
       y.number_field("move_max_s", pc.move_max_s, limits::kPeriodS),
       vec3_field(y, "turntable_rates", pc.turntable_rates), y.number_field("spin_s", pc.spin_s, limits::kPeriodS),
       y.number_field("ramp_s", pc.ramp_s, limits::kPeriodS), y.number_field("rest_s", pc.rest_s, limits::kRestS)},
      "a mapping");
}

Status apply_temperature(const text::YamlReader& y, const YAML::Node& node, TemperatureConfig& t,
                         const std::string& p) {
  return y.read_map(node, p,
                    {y.number_field("start_c", t.start_c, limits::kTemperatureC),
                     y.number_field("end_c", t.end_c, limits::kTemperatureC),
                     y.number_field("time_constant_s", t.time_constant_s, limits::kTimeConstantS),
                     y.number_field("ref_c", t.ref_c, limits::kTemperatureC)},
                    "a mapping");
}

Status apply_device(const text::YamlReader& y, const YAML::Node& node, DeviceConfig& d, const std::string& p) {
  const text::YamlField precision{"precision", [&](const YAML::Node& v, const std::string& key) -> Status {
                                    const auto bits = y.unsigned_integer(v, key, 64);
                                    if (!bits) return fail(bits.error());
                                    if (*bits != 16 && *bits != 32) return y.fail(v, key, "expected 16 or 32");
                                    d.precision32 = *bits == 32;
                                    return {};
                                  }};
  const text::YamlField scale16{"gyr_i_rad_scale16", [&](const YAML::Node& v, const std::string& key) {
                                  return text::into(d.gyr_i_rad_scale16, y.number_in(v, key, limits::kGyrScale16));
                                }};
  const text::YamlField rates{
      "valid_rates", [&](const YAML::Node& v, const std::string& key) -> Status {
        if (!v.IsSequence() || v.size() == 0) return y.fail(v, key, "expected a non-empty sequence of rates (Hz)");
        d.valid_rates.clear();
        for (std::size_t i = 0; i < v.size(); ++i) {
          std::uint32_t r = 0;
          if (Status s = text::into(r, y.integer_in(v[i], text::element(key, i), limits::kValidRate)); !s) return s;
          d.valid_rates.push_back(r);
        }
        return {};
      }};
  return y.read_map(
      node, p,
      {y.unsigned_field("sensor_id", d.sensor_id, 0xFFFF), y.unsigned_field("transmit_mask", d.transmit_mask, 0x1FFFF),
       precision, y.boolean_field("radians", d.radians), y.unsigned_field("acc_range_g", d.acc_range_g, 0xFFFFFFFF),
       y.unsigned_field("gyr_range_dps", d.gyr_range_dps, 0xFFFFFFFF),
       y.unsigned_field("uart_baud", d.uart_baud, 0xFFFFFFFF),
       y.unsigned_field("start_ticks", d.start_ticks, 0xFFFFFFFF),
       y.boolean_field("start_in_command_mode", d.start_in_command_mode),
       y.boolean_field("strict_command_mode", d.strict_command_mode),
       y.boolean_field("legacy_host_checksum", d.legacy_host_checksum), scale16, rates,
       y.string_field("model", d.model), y.string_field("firmware", d.firmware), y.string_field("serial", d.serial),
       y.string_field("filter_version", d.filter_version),
       y.number_field("gyr_calibration_s", d.gyr_calibration_s, limits::kGyrCalibrationS)},
      "a mapping");
}

Status apply_faults(const text::YamlReader& y, const YAML::Node& node, FaultConfig& f, const std::string& p) {
  return y.read_map(
      node, p,
      {y.number_field("bit_error_rate", f.bit_error_rate, limits::kProbability),
       y.number_field("drop_rate", f.drop_rate, limits::kProbability), y.boolean_field("drop_xonxoff", f.drop_xonxoff),
       y.number_field("garbage_every_s", f.garbage_every_s, limits::kFaultTimeS),
       y.integer_field("garbage_max_bytes", f.garbage_max_bytes, limits::kGarbageBytes),
       y.number_field("stall_s", f.stall_s, limits::kFaultTimeS),
       y.number_field("stall_every_s", f.stall_every_s, limits::kFaultTimeS),
       y.number_field("disconnect_after_s", f.disconnect_after_s, limits::kFaultTimeS),
       y.number_field("reappear_after_s", f.reappear_after_s, limits::kFaultTimeS),
       y.string_field("reappear_serial", f.reappear_serial),
       y.number_field("reboot_every_s", f.reboot_every_s, limits::kFaultTimeS),
       y.boolean_field("baud_mismatch", f.baud_mismatch),
       y.number_field("clock_drift_ppm", f.clock_drift_ppm, limits::kClockDriftPpm),
       y.boolean_field("affect_replies", f.affect_replies)},
      "a mapping");
}

Status apply_root(const text::YamlReader& y, SimConfig& c) {
  const YAML::Node& root = y.root();
  if (root.IsNull()) return {};  // empty document: defaults
  auto section = [&y](const char* name, auto apply, auto& part) {
    return text::YamlField{
        name, [&y, apply, &part](const YAML::Node& v, const std::string& key) { return apply(y, v, part, key); }};
  };
  return y.read_map(root, "",
                    {y.unsigned_field("seed", c.seed, ~0ull), y.number_field("rate_hz", c.rate_hz, limits::kRateHz),
                     y.number_field("duration_s", c.duration_s), y.number_field("gravity", c.gravity, limits::kGravity),
                     section("profile", apply_profile, c.profile), section("acc", apply_triad, c.acc),
                     section("gyr", apply_triad, c.gyr), section("temperature", apply_temperature, c.temperature),
                     section("device", apply_device, c.device), section("faults", apply_faults, c.faults)},
                    "a mapping of configuration keys");
}

// The first range check validate() fails: the key at fault and what it must be.
struct Problem {
  std::string key, what;
};
std::optional<Problem> check(const SimConfig& c);

}  // namespace

namespace {
Status apply(const text::YamlReader& y, SimConfig& cfg) {
  SimConfig work = cfg;  // all or nothing
  try {
    if (Status s = apply_root(y, work); !s) return s;
  } catch (const std::exception& e) {  // defensive: yaml-cpp throws on odd node shapes
    return fail(y.source() + ": malformed configuration: " + e.what());
  }
  // A range error names the line of the key that set it (when this document set it).
  if (const auto p = check(work)) return y.fail_key(p->key, p->what);
  cfg = work;
  return {};
}
}  // namespace

Status apply_yaml(const std::string& yaml_text, SimConfig& cfg, const std::string& source) {
  const auto y = text::YamlReader::load_string(yaml_text, source);
  if (!y) return fail(y.error());
  return apply(*y, cfg);
}

Expected<SimConfig> load_sim_config(const std::string& path) {
  const auto y = text::YamlReader::load_file(path);
  if (!y) return fail(y.error());
  // Zero bytes is a file that was never written (or truncated), not "all defaults" (a file of comments is that).
  std::error_code ec;
  if (y->root().IsNull() && std::filesystem::file_size(path, ec) == 0 && !ec)
    return fail(path + ": empty file (expected a YAML map of settings, docs/simulator.md)");
  SimConfig c = default_config();
  if (Status s = apply(*y, c); !s) return fail(std::move(s).error());
  return c;
}

namespace {

// The key, the value and the range it must be in (limits.hpp): the message names all three.
std::optional<Problem> outside(const std::string& key, double v, const text::NumberRange& r) {
  if (r.contains(v)) return std::nullopt;
  return Problem{key, text::out_of_range(text::shortest(v), r)};
}

std::optional<Problem> check_triad(const TriadConfig& t, const std::string& p) {
  using namespace limits;
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (t.T(i, i) != 1.0)
      return Problem{text::element(text::element(p + ".T", ui), ui),
                     "'" + text::shortest(t.T(i, i)) +
                         "': a diagonal element must be exactly 1 (unit-diagonal "
                         "misalignment; the scale is K)"};
    for (int j = 0; j < 3; ++j)
      if (j != i)
        if (auto e = outside(text::element(text::element(p + ".T", ui), static_cast<std::size_t>(j)), t.T(i, j),
                             kMisalignment))
          return e;
    if (auto e = outside(text::element(p + ".K", ui), std::abs(t.K(i)), kScale)) return e;
    if (auto e = outside(text::element(p + ".b", ui), t.b(i), kBias)) return e;
    if (auto e = outside(text::element(p + ".temp_coeff", ui), t.temp_coeff(i), kTempCoeff)) return e;
  }
  if (std::abs((t.T * t.K.asDiagonal()).determinant()) < 1e-9) return Problem{p, "T K is singular"};
  if (auto e = outside(p + ".noise_density", t.noise_density, kNoise)) return e;
  if (auto e = outside(p + ".random_walk", t.random_walk, kNoise)) return e;
  if (auto e = outside(p + ".quantization", t.quantization, kQuantization)) return e;
  for (std::size_t i = 0; i < t.bias_instability.size(); ++i) {
    const std::string k = text::element(p + ".bias_instability", i);
    if (auto e = outside(k + ".B", t.bias_instability[i].B, kBiasInstability)) return e;
    if (auto e = outside(k + ".tau", t.bias_instability[i].tau, kCorrelationS)) return e;
  }
  return std::nullopt;
}

std::optional<Problem> check(const SimConfig& c) {
  using namespace limits;
  if (auto e = outside("rate_hz", c.rate_hz, kRateHz)) return e;
  if (c.duration_s != -1 && !kDurationS.contains(c.duration_s))
    return Problem{"duration_s",
                   text::out_of_range(text::shortest(c.duration_s), kDurationS) + ", or -1 for the profile's length"};
  if (auto e = outside("gravity", c.gravity, kGravity)) return e;
  const ProfileConfig& p = c.profile;
  for (const auto& [key, v, r] : {std::tuple{"initial_static_s", p.initial_static_s, kRestS},
                                  {"face_hold_s", p.face_hold_s, kPeriodS},
                                  {"rotation_s", p.rotation_s, kPeriodS},
                                  {"hold_min_s", p.hold_min_s, kPeriodS},
                                  {"hold_max_s", p.hold_max_s, kPeriodS},
                                  {"move_min_s", p.move_min_s, kPeriodS},
                                  {"move_max_s", p.move_max_s, kPeriodS},
                                  {"spin_s", p.spin_s, kPeriodS},
                                  {"ramp_s", p.ramp_s, kPeriodS},
                                  {"rest_s", p.rest_s, kRestS},
                                  {"face_cycles", static_cast<double>(p.face_cycles), kFaceCycles},
                                  {"poses", static_cast<double>(p.poses), kPoses}})
    if (auto e = outside(std::string("profile.") + key, v, r)) return e;
  for (std::size_t i = 0; i < 3; ++i)
    if (auto e = outside(text::element("profile.turntable_rates", i), p.turntable_rates(static_cast<int>(i)),
                         kTurntableRate))
      return e;
  if (p.hold_max_s < p.hold_min_s) return Problem{"profile.hold_max_s", "must be >= hold_min_s"};
  if (p.move_max_s < p.move_min_s) return Problem{"profile.move_max_s", "must be >= move_min_s"};
  if (auto t = check_triad(c.acc, "acc")) return t;
  if (auto t = check_triad(c.gyr, "gyr")) return t;
  const TemperatureConfig& tc = c.temperature;
  for (const auto& [key, v, r] : {std::tuple{"start_c", tc.start_c, kTemperatureC},
                                  {"end_c", tc.end_c, kTemperatureC},
                                  {"time_constant_s", tc.time_constant_s, kTimeConstantS},
                                  {"ref_c", tc.ref_c, kTemperatureC}})
    if (auto e = outside(std::string("temperature.") + key, v, r)) return e;
  const DeviceConfig& d = c.device;
  if (d.acc_range_g != 2 && d.acc_range_g != 4 && d.acc_range_g != 8 && d.acc_range_g != 16)
    return Problem{"device.acc_range_g", "'" + std::to_string(d.acc_range_g) + "': expected 2, 4, 8 or 16"};
  if (d.gyr_range_dps != 400 && d.gyr_range_dps != 1000 && d.gyr_range_dps != 2000)
    return Problem{"device.gyr_range_dps", "'" + std::to_string(d.gyr_range_dps) + "': expected 400, 1000 or 2000"};
  bool baud_ok = false;
  for (const std::uint32_t b : {9600u, 19200u, 38400u, 57600u, 115200u, 230400u, 256000u, 460800u, 921600u})
    baud_ok = baud_ok || d.uart_baud == b;
  if (!baud_ok)
    return Problem{"device.uart_baud", "'" + std::to_string(d.uart_baud) +
                                           "': expected an IG1 baud rate, one of 9600, 19200, 38400, 57600, 115200, "
                                           "230400, 256000, 460800 or 921600"};
  if (auto e = outside("device.gyr_i_rad_scale16", d.gyr_i_rad_scale16, kGyrScale16)) return e;
  for (std::size_t i = 0; i < d.valid_rates.size(); ++i)
    if (auto e = outside(text::element("device.valid_rates", i), d.valid_rates[i], kValidRate)) return e;
  if (d.valid_rates.empty()) return Problem{"device.valid_rates", "expected a non-empty sequence of rates (Hz)"};
  if (auto e = outside("device.gyr_calibration_s", d.gyr_calibration_s, kGyrCalibrationS)) return e;
  for (const auto* s : {&d.model, &d.firmware, &d.serial, &d.filter_version})
    if (s->size() > 24) return Problem{"device", "model/firmware/serial/filter_version strings are at most 24 chars"};
  const FaultConfig& f = c.faults;
  for (const auto& [key, v, r] : {std::tuple{"bit_error_rate", f.bit_error_rate, kProbability},
                                  {"drop_rate", f.drop_rate, kProbability},
                                  {"garbage_every_s", f.garbage_every_s, kFaultTimeS},
                                  {"garbage_max_bytes", static_cast<double>(f.garbage_max_bytes), kGarbageBytes},
                                  {"stall_s", f.stall_s, kFaultTimeS},
                                  {"stall_every_s", f.stall_every_s, kFaultTimeS},
                                  {"disconnect_after_s", f.disconnect_after_s, kFaultTimeS},
                                  {"reappear_after_s", f.reappear_after_s, kFaultTimeS},
                                  {"reboot_every_s", f.reboot_every_s, kFaultTimeS},
                                  {"clock_drift_ppm", f.clock_drift_ppm, kClockDriftPpm}})
    if (auto e = outside(std::string("faults.") + key, v, r)) return e;
  if (f.reboot_every_s > 0 && f.reboot_every_s < 0.05)
    return Problem{"faults.reboot_every_s", "must be 0 (off) or at least 0.05 s"};
  if (f.reappear_serial.size() > 24) return Problem{"faults.reappear_serial", "at most 24 characters"};
  if (f.stall_s > 0 && f.stall_every_s <= f.stall_s)
    return Problem{"faults.stall_every_s", "must be > stall_s when stalls are on"};
  return std::nullopt;
}

}  // namespace

Status validate(const SimConfig& c) {
  if (const auto p = check(c)) return fail(p->key + ": " + p->what);
  return {};
}

namespace {
void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << text::YamlNumbers{{v.data(), 3}};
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
  e << YAML::Key << "noise_density" << YAML::Value << text::YamlNumber{t.noise_density};
  e << YAML::Key << "random_walk" << YAML::Value << text::YamlNumber{t.random_walk};
  e << YAML::Key << "bias_instability" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const auto& gm : t.bias_instability)
    e << YAML::BeginMap << YAML::Key << "B" << YAML::Value << text::YamlNumber{gm.B} << YAML::Key << "tau"
      << YAML::Value << text::YamlNumber{gm.tau} << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "quantization" << YAML::Value << text::YamlNumber{t.quantization};
  e << YAML::Key << "temp_coeff" << YAML::Value;
  emit_vec(e, t.temp_coeff);
  e << YAML::EndMap;
}
}  // namespace

std::string to_yaml(const SimConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "seed" << YAML::Value << c.seed;
  e << YAML::Key << "rate_hz" << YAML::Value << text::YamlNumber{c.rate_hz};
  e << YAML::Key << "duration_s" << YAML::Value << text::YamlNumber{c.duration_s};
  e << YAML::Key << "gravity" << YAML::Value << text::YamlNumber{c.gravity};
  const ProfileConfig& p = c.profile;
  e << YAML::Key << "profile" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << profile_name(p.type);
  e << YAML::Key << "initial_static_s" << YAML::Value << text::YamlNumber{p.initial_static_s};
  e << YAML::Key << "face_hold_s" << YAML::Value << text::YamlNumber{p.face_hold_s};
  e << YAML::Key << "face_cycles" << YAML::Value << p.face_cycles;
  e << YAML::Key << "rotation_s" << YAML::Value << text::YamlNumber{p.rotation_s};
  e << YAML::Key << "poses" << YAML::Value << p.poses;
  e << YAML::Key << "hold_min_s" << YAML::Value << text::YamlNumber{p.hold_min_s};
  e << YAML::Key << "hold_max_s" << YAML::Value << text::YamlNumber{p.hold_max_s};
  e << YAML::Key << "move_min_s" << YAML::Value << text::YamlNumber{p.move_min_s};
  e << YAML::Key << "move_max_s" << YAML::Value << text::YamlNumber{p.move_max_s};
  e << YAML::Key << "turntable_rates" << YAML::Value;
  emit_vec(e, p.turntable_rates);
  e << YAML::Key << "spin_s" << YAML::Value << text::YamlNumber{p.spin_s};
  e << YAML::Key << "ramp_s" << YAML::Value << text::YamlNumber{p.ramp_s};
  e << YAML::Key << "rest_s" << YAML::Value << text::YamlNumber{p.rest_s};
  e << YAML::EndMap;
  emit_triad(e, "acc", c.acc, "m/s^2; N m/s^2/sqrt(Hz); K m/s^3/sqrt(Hz)");
  emit_triad(e, "gyr", c.gyr, "rad/s; N rad/s/sqrt(Hz); K rad/s^2/sqrt(Hz)");
  e << YAML::Key << "temperature" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "start_c" << YAML::Value << text::YamlNumber{c.temperature.start_c};
  e << YAML::Key << "end_c" << YAML::Value << text::YamlNumber{c.temperature.end_c};
  e << YAML::Key << "time_constant_s" << YAML::Value << text::YamlNumber{c.temperature.time_constant_s};
  e << YAML::Key << "ref_c" << YAML::Value << text::YamlNumber{c.temperature.ref_c};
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
  e << YAML::Key << "gyr_i_rad_scale16" << YAML::Value << text::YamlNumber{static_cast<double>(d.gyr_i_rad_scale16)};
  e << YAML::Key << "valid_rates" << YAML::Value << YAML::Flow << d.valid_rates;
  e << YAML::Key << "model" << YAML::Value << YAML::DoubleQuoted << d.model;
  e << YAML::Key << "firmware" << YAML::Value << YAML::DoubleQuoted << d.firmware;
  e << YAML::Key << "serial" << YAML::Value << YAML::DoubleQuoted << d.serial;
  e << YAML::Key << "filter_version" << YAML::Value << YAML::DoubleQuoted << d.filter_version;
  e << YAML::Key << "gyr_calibration_s" << YAML::Value << text::YamlNumber{d.gyr_calibration_s};
  e << YAML::EndMap;
  const FaultConfig& f = c.faults;
  e << YAML::Key << "faults" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "bit_error_rate" << YAML::Value << text::YamlNumber{f.bit_error_rate};
  e << YAML::Key << "drop_rate" << YAML::Value << text::YamlNumber{f.drop_rate};
  e << YAML::Key << "drop_xonxoff" << YAML::Value << f.drop_xonxoff;
  e << YAML::Key << "garbage_every_s" << YAML::Value << text::YamlNumber{f.garbage_every_s};
  e << YAML::Key << "garbage_max_bytes" << YAML::Value << f.garbage_max_bytes;
  e << YAML::Key << "stall_s" << YAML::Value << text::YamlNumber{f.stall_s};
  e << YAML::Key << "stall_every_s" << YAML::Value << text::YamlNumber{f.stall_every_s};
  e << YAML::Key << "disconnect_after_s" << YAML::Value << text::YamlNumber{f.disconnect_after_s};
  e << YAML::Key << "reappear_after_s" << YAML::Value << text::YamlNumber{f.reappear_after_s};
  e << YAML::Key << "reappear_serial" << YAML::Value << YAML::DoubleQuoted << f.reappear_serial;
  e << YAML::Key << "reboot_every_s" << YAML::Value << text::YamlNumber{f.reboot_every_s};
  e << YAML::Key << "baud_mismatch" << YAML::Value << f.baud_mismatch;
  e << YAML::Key << "clock_drift_ppm" << YAML::Value << text::YamlNumber{f.clock_drift_ppm};
  e << YAML::Key << "affect_replies" << YAML::Value << f.affect_replies;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace imurt::sim
