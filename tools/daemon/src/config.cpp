// imurtd's configuration (config.hpp).
#include "imurt/daemon/config.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "imurt/pipeline/calib_reload.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/text/yaml.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::daemon {

namespace {

// Fails for one field of one IMU: where it was configured (file:line:column: key, or the flag) and what is wrong.
using FailAt = std::function<Unexpected(const std::string& field, const std::string& what)>;

// A ROS name segment list: letters, digits, '_' and '/', no segment starting with a digit, no "//".
bool valid_ros_name(const std::string& s, bool allow_slash) {
  bool segment_start = true;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '/') {
      if (!allow_slash || segment_start) return false;
      segment_start = true;
      continue;
    }
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!alpha && !(digit && !segment_start)) return false;
    segment_start = false;
  }
  return !s.empty() && !segment_start;
}

Status check_imu(const ImuConfig& imu, const FailAt& at) {
  if (imu.port.empty()) return at("port", "expected the serial port (e.g. /dev/ttyUSB0)");
  if (!transport::is_supported_baud(imu.baud))
    return at("baud", "'" + std::to_string(imu.baud) + "'" +
                          ": expected one of 9600, 19200, 38400, 57600, 115200, 230400, 256000, 460800, 921600");
  auto outside = [&at](const char* field, double v, const text::NumberRange& r) -> Status {
    if (r.contains(v)) return {};
    return at(field, text::out_of_range(text::number_text(v), r));
  };
  for (const auto& [field, v, r] : {std::tuple{"rate", static_cast<double>(imu.rate_hz), kRateHz},
                                    {"rt_priority", static_cast<double>(imu.rt_priority), kRtPriority},
                                    {"cpu", static_cast<double>(imu.cpu), kCpu},
                                    {"read_period_ms", static_cast<double>(imu.read_period_ms), kReadPeriodMs},
                                    {"threads", static_cast<double>(imu.threads), kThreads}})
    if (Status s = outside(field, v, r); !s) return s;
  std::string ns = imu.ros_namespace;
  while (!ns.empty() && ns.front() == '/') ns.erase(0, 1);
  if (!valid_ros_name(ns, true))
    return at("namespace", "'" + imu.ros_namespace + "': expected a ROS name (letters, digits, '_', '/')");
  if (imu.frame_id.empty()) return at("frame_id", "expected a non-empty frame id");
  if (imu.noise) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (Status s = outside(("noise.gyro[" + std::to_string(i) + "]").c_str(), imu.noise->gyro[i], kGyroNoise); !s)
        return s;
      if (Status s = outside(("noise.accel[" + std::to_string(i) + "]").c_str(), imu.noise->accel[i], kAccelNoise); !s)
        return s;
    }
  }
  if (!imu.recording.directory.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(imu.recording.directory, ec))
      return at("recording", "directory " + imu.recording.directory + " does not exist");
    const RecordingConfig& r = imu.recording;
    for (const auto& [field, v, range] :
         {std::tuple{"recording.max_file_bytes", static_cast<double>(r.max_file_bytes), kMaxFileBytes},
          {"recording.max_file_seconds", r.max_file_seconds, kMaxFileSeconds},
          {"recording.max_files", static_cast<double>(r.max_files), kMaxFiles}})
      if (Status s = outside(field, v, range); !s) return s;
  }
  if (!imu.calibration.empty()) {
    pipeline::ImuPipelineConfig pc;
    pc.session.stream_rate_hz = imu.rate_hz;
    const auto loaded =
        pipeline::load_calibration_for(imu.calibration, pc.corrector, pipeline::wire_scales(pc.session));
    if (!loaded) return at("calibration", loaded.error().message);
  }
  return {};
}

Status check_unique_namespaces(const DaemonConfig& cfg,
                               const std::function<Unexpected(std::size_t, const std::string&)>& at) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < cfg.imus.size(); ++i) {
    if (!seen.insert(ros2::dds_topic(cfg.imus[i].ros_namespace, "")).second)
      return at(i, "'" + cfg.imus[i].ros_namespace + "' is used by another IMU: expected one namespace per IMU");
  }
  return {};
}

Status read_noise(const text::YamlReader& y, const YAML::Node& node, const std::string& key,
                  std::optional<NoiseDensity>& out) {
  NoiseDensity n;
  if (Status s = y.read_map(node, key,
                            {y.numbers_field("gyro", {n.gyro.data(), 3}, "[N_x, N_y, N_z] in rad/s/sqrt(Hz)"),
                             y.numbers_field("accel", {n.accel.data(), 3}, "[N_x, N_y, N_z] in m/s^2/sqrt(Hz)")},
                            "a map {gyro, accel}");
      !s)
    return s;
  out = n;
  return {};
}

Status read_recording(const text::YamlReader& y, const YAML::Node& node, const std::string& key, RecordingConfig& r) {
  return y.read_map(node, key,
                    {y.string_field("directory", r.directory, "an existing directory"),
                     y.integer_field("max_file_bytes", r.max_file_bytes, kMaxFileBytes),
                     y.number_field("max_file_seconds", r.max_file_seconds, kMaxFileSeconds),
                     y.integer_field("max_files", r.max_files, kMaxFiles)},
                    "a map {directory, max_file_bytes, max_file_seconds, max_files}");
}

Status read_outputs(const text::YamlReader& y, const YAML::Node& node, const std::string& key, ImuOutputs& outs) {
  if (!node.IsSequence()) return y.fail(node, key, "expected a sequence of quaternion, mag, mag_raw, temperature");
  outs = ImuOutputs{};
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string k = text::element(key, i);
    const auto name = y.string(node[i], k);
    if (!name) return fail(name.error());
    if (Status s = add_output(*name, outs); !s) return y.fail(node[i], k, s.error().message);
  }
  return {};
}

Status read_imu(const text::YamlReader& y, const YAML::Node& node, const std::string& key, ImuConfig& imu) {
  imu.key = key;
  const text::YamlField can{"can", [&](const YAML::Node& v, const std::string& k) -> Status {
                              return y.fail(v, k, "CAN interfaces are not supported yet: expected port");
                            }};
  const text::YamlField noise{
      "noise", [&](const YAML::Node& v, const std::string& k) { return read_noise(y, v, k, imu.noise); }};
  const text::YamlField recording{
      "recording", [&](const YAML::Node& v, const std::string& k) { return read_recording(y, v, k, imu.recording); }};
  const text::YamlField outputs{
      "outputs", [&](const YAML::Node& v, const std::string& k) { return read_outputs(y, v, k, imu.outputs); }};
  if (Status s =
          y.read_map(node, key,
                     {y.string_field("port", imu.port), can, y.unsigned_field("baud", imu.baud, 4'000'000),
                      y.integer_field("rate", imu.rate_hz, kRateHz), y.string_field("calibration", imu.calibration),
                      y.string_field("namespace", imu.ros_namespace), y.string_field("frame_id", imu.frame_id),
                      y.integer_field("rt_priority", imu.rt_priority, kRtPriority),
                      y.integer_field("cpu", imu.cpu, kCpu), y.integer_field("threads", imu.threads, kThreads),
                      y.integer_field("read_period_ms", imu.read_period_ms, kReadPeriodMs), noise,
                      y.boolean_field("live_allan", imu.live_allan), recording, outputs},
                     "a map with port, rate, calibration, namespace, frame_id, ...");
      !s)
    return s;
  // The checks across fields, at the field's own line (or the IMU's when the field is absent).
  return check_imu(imu, [&](const std::string& field, const std::string& what) {
    const std::string k = text::child(key, field);
    const auto at = y.find(k);  // the field's own node (noise.gyro[1]), else the IMU's
    return y.fail(at ? *at : node, k, what);
  });
}

Status read_publication(const text::YamlReader& y, const YAML::Node& node, const std::string& key,
                        ros2::DdsSettings& dds) {
  bool have_domain = false;
  std::uint32_t domain = 0;
  const text::YamlField domain_field{"domain_id", [&](const YAML::Node& v, const std::string& k) {
                                       have_domain = true;
                                       return text::into(domain, y.integer_in(v, k, kDomainId));
                                     }};
  const text::YamlField network{"network", [&](const YAML::Node& v, const std::string& k) -> Status {
                                  const auto s = y.string(v, k);
                                  if (!s) return fail(s.error());
                                  if (s->empty() || s->find_first_of("<>\"&' ") != std::string::npos)
                                    return y.fail(v, k, "expected loopback, auto, or an interface name or address");
                                  dds.network = *s;
                                  return {};
                                }};
  const text::YamlField depth{"depth", [&](const YAML::Node& v, const std::string& k) -> Status {
                                return text::into(dds.depth, y.integer_in(v, k, kDepth));
                              }};
  if (Status s = y.read_map(node, key, {domain_field, network, depth}, "a map {domain_id, network, depth}"); !s)
    return s;
  if (have_domain) dds.domain_id = static_cast<int>(domain);
  return {};
}

}  // namespace

Status add_output(const std::string& name, ImuOutputs& outs) {
  bool* flag = name == "quaternion"    ? &outs.quaternion
               : name == "mag"         ? &outs.mag
               : name == "mag_raw"     ? &outs.mag_raw
               : name == "temperature" ? &outs.temperature
                                       : nullptr;
  if (flag == nullptr) return fail("'" + name + "': expected one of quaternion, mag, mag_raw, temperature");
  if (*flag) return fail("'" + name + "' is listed twice");
  if ((name == "mag" && outs.mag_raw) || (name == "mag_raw" && outs.mag))
    return fail("mag and mag_raw both feed the mag topic: expected one of them");
  *flag = true;
  return {};
}

Expected<DaemonConfig> parse_config(const std::string& text, const std::string& source) {
  auto reader = text::YamlReader::load_string(text, source);
  if (!reader) return fail(reader.error());
  const text::YamlReader& y = *reader;
  DaemonConfig cfg;
  cfg.source = source;
  std::vector<YAML::Node> imu_nodes;
  const text::YamlField imus{"imus", [&](const YAML::Node& v, const std::string& k) -> Status {
                               if (!v.IsSequence() || v.size() == 0)
                                 return y.fail(v, k, "expected a sequence of one or more IMUs");
                               for (std::size_t i = 0; i < v.size(); ++i) {
                                 ImuConfig imu;
                                 if (Status s = read_imu(y, v[i], text::element(k, i), imu); !s) return s;
                                 cfg.imus.push_back(std::move(imu));
                                 imu_nodes.push_back(v[i]);
                               }
                               return {};
                             }};
  const text::YamlField publication{
      "publication", [&](const YAML::Node& v, const std::string& k) { return read_publication(y, v, k, cfg.dds); }};
  if (Status s = y.read_map(y.root(), "", {imus, publication, y.string_field("socket", cfg.socket_path)},
                            "a map with imus, publication, socket");
      !s)
    return fail(s.error());
  if (cfg.imus.empty()) return y.fail(y.root(), "imus", "missing, expected a sequence of one or more IMUs");
  if (Status s = check_unique_namespaces(cfg,
                                         [&](std::size_t i, const std::string& what) {
                                           const YAML::Node& n = imu_nodes[i];
                                           return y.fail(n["namespace"] ? n["namespace"] : n,
                                                         text::child(text::element("imus", i), "namespace"), what);
                                         });
      !s)
    return fail(s.error());
  return cfg;
}

Expected<DaemonConfig> load_config(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return fail(path + ": cannot open for reading: " + std::strerror(errno), errno);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return fail(path + ": cannot read: " + std::strerror(EISDIR), EISDIR);
  std::ostringstream text;
  text << f.rdbuf();
  return parse_config(text.str(), path);
}

Status validate(const DaemonConfig& cfg) {
  if (cfg.imus.empty()) return fail(cfg.source + ": no IMU configured");
  for (const ImuConfig& imu : cfg.imus) {
    if (Status s = check_imu(imu,
                             [&](const std::string& field, const std::string& what) {
                               std::string msg = imu.key;
                               msg.append(" ").append(field).append(": ").append(what);
                               return fail(std::move(msg));
                             });
        !s)
      return s;
  }
  return check_unique_namespaces(
      cfg, [&](std::size_t i, const std::string& what) { return fail(cfg.imus[i].key + " namespace: " + what); });
}

std::vector<std::string> keys_needing_restart(const ImuConfig& running, const ImuConfig& next) {
  std::vector<std::string> keys;
  auto differs = [&keys](bool d, const char* key) {
    if (d) keys.emplace_back(key);
  };
  differs(running.port != next.port, "port");
  differs(running.baud != next.baud, "baud");
  differs(running.rate_hz != next.rate_hz, "rate");
  differs(running.rt_priority != next.rt_priority, "rt_priority");
  differs(running.cpu != next.cpu, "cpu");
  differs(running.threads != next.threads, "threads");
  differs(running.read_period_ms != next.read_period_ms, "read_period_ms");
  differs(running.live_allan != next.live_allan, "live_allan");
  const RecordingConfig &ra = running.recording, &rb = next.recording;
  differs(ra.directory != rb.directory || ra.max_file_bytes != rb.max_file_bytes ||
              ra.max_file_seconds != rb.max_file_seconds || ra.max_files != rb.max_files,
          "recording");
  const ImuOutputs &oa = running.outputs, &ob = next.outputs;
  differs(oa.quaternion != ob.quaternion || oa.mag != ob.mag || oa.mag_raw != ob.mag_raw ||
              oa.temperature != ob.temperature,
          "outputs");
  return keys;
}

std::vector<std::string> keys_needing_restart(const DaemonConfig& running, const DaemonConfig& next) {
  std::vector<std::string> keys;
  if (running.dds.domain_id != next.dds.domain_id || running.dds.network != next.dds.network ||
      running.dds.depth != next.dds.depth)
    keys.emplace_back("publication");
  if (running.socket_path != next.socket_path) keys.emplace_back("socket");
  return keys;
}

bool same_noise(const std::optional<NoiseDensity>& a, const std::optional<NoiseDensity>& b) noexcept {
  if (a.has_value() != b.has_value()) return false;
  return !a || (a->gyro == b->gyro && a->accel == b->accel);
}

}  // namespace imurt::daemon
