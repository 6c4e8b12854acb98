// Simulator configuration: motion profile, per-triad error model, device power-up settings, fault injection.
// Every field has the default documented in docs/simulator.md; all values SI unless the name says otherwise.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "imurt/core/expected.hpp"

namespace imurt::sim {

enum class ProfileType { kStatic, kSixFace, kMultiPose, kTurntable };

/// "static", "six-face", "multi-pose", "turntable".
const char* profile_name(ProfileType p) noexcept;
/// Parses a profile name; false when unknown.
bool parse_profile(const std::string& name, ProfileType& out) noexcept;

struct ProfileConfig {
  ProfileType type = ProfileType::kStatic;
  double initial_static_s = 50.0;  ///< multi-pose: initial still period (six-face/turntable: first rest)
  // six-face
  double face_hold_s = 10.0;  ///< still time per face
  int face_cycles = 1;        ///< six-face: the six-face sequence this many times in a row (>= 1)
  double rotation_s = 3.0;    ///< smooth rotation between faces
  // multi-pose
  int poses = 40;                             ///< attitudes after the initial static period (protocol: 36-50)
  double hold_min_s = 2.0, hold_max_s = 4.0;  ///< still time per attitude, uniform in [min, max]
  double move_min_s = 1.0, move_max_s = 2.0;  ///< rotation time between attitudes, uniform in [min, max]
  // turntable
  Eigen::Vector3d turntable_rates = Eigen::Vector3d::Constant(1.5707963267948966);  ///< rad/s per axis (x, y, z)
  double spin_s = 10.0;  ///< time at constant rate per axis and sense
  double ramp_s = 1.0;   ///< raised-cosine spin-up / spin-down
  double rest_s = 5.0;   ///< still time between spins
};

/// One first-order Gauss-Markov bias-instability term (see docs/simulator.md for the B <-> sigma relation).
struct GaussMarkov {
  double B = 0.0;    ///< bias instability (Allan plateau 0.664 B), SI units of the triad
  double tau = 100;  ///< correlation time, s
};

/// Error model of one triad in the corrector's convention: raw = (T K)^-1 a_true + b + noise; all in SI.
struct TriadConfig {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  ///< misalignment, unit diagonal
  Eigen::Vector3d K = Eigen::Vector3d::Ones();      ///< scale (physical per raw unit)
  Eigen::Vector3d b = Eigen::Vector3d::Zero();      ///< bias, raw units (SI)
  double noise_density = 0.0;  ///< white noise N: m/s^2/sqrt(Hz) or rad/s/sqrt(Hz); discrete std N/sqrt(dt)
  double random_walk = 0.0;    ///< bias random walk K: m/s^3/sqrt(Hz) or rad/s^2/sqrt(Hz); step std K*sqrt(dt)
  std::vector<GaussMarkov> bias_instability;             ///< optional sum of Gauss-Markov terms
  double quantization = 0.0;                             ///< optional LSB in SI units applied to raw (0: off)
  Eigen::Vector3d temp_coeff = Eigen::Vector3d::Zero();  ///< bias drift per degC of (temperature - ref)
};

/// Temperature profile: exponential warm-up T(t) = end + (start - end) exp(-t / time_constant).
struct TemperatureConfig {
  double start_c = 25.0, end_c = 25.0, time_constant_s = 600.0;
  double ref_c = 25.0;  ///< temperature at which the bias equals b
};

/// Power-up settings of the simulated IG1 (what SET_* changes; RESTORE_FACTORY_VALUE returns to these).
struct DeviceConfig {
  std::uint16_t sensor_id = 1;
  std::uint32_t transmit_mask = 0x1080D;  ///< acc raw, gyro I raw, gyro II raw, quaternion, temperature
  bool precision32 = true;
  bool radians = false;
  std::uint32_t acc_range_g = 16;
  std::uint32_t gyr_range_dps = 2000;
  std::uint32_t uart_baud = 921600;
  std::uint32_t start_ticks = 0;       ///< timestamp counter at power-up (set near 2^32 to test the wrap)
  bool start_in_command_mode = false;  ///< IG1 streams on power-up; RS485 variants start in command mode
  bool strict_command_mode = true;     ///< SET/GET other than mode switches are NACKed while streaming
  bool legacy_host_checksum = false;   ///< firmware 3.0-3.1.2: host frames carry the legacy checksum
  float gyr_i_rad_scale16 = 100.f;     ///< 16-bit gyro I scale in radians mode (sources say 100 or 1000)
  std::vector<std::uint32_t> valid_rates{5, 10, 50, 100, 250, 500};  ///< SET_STREAM_FREQ accepts these
  std::string model = "LPMS-IG1-SIM";
  std::string firmware = "imurt-sim 0.1.0";
  std::string serial = "SIM0000001";
  std::string filter_version = "imurt-sim-filter 1";
  double gyr_calibration_s = 1.0;  ///< START_GYR_CALIBRATION averages gyro I for this long
};

struct FaultConfig {
  double bit_error_rate = 0.0;      ///< probability per byte of one flipped bit
  double drop_rate = 0.0;           ///< probability per byte of being dropped
  bool drop_xonxoff = false;        ///< drop every 0x11 / 0x13 byte, as XON/XOFF flow control does
  double garbage_every_s = 0.0;     ///< a burst of random bytes between frames every S seconds (0: off)
  int garbage_max_bytes = 48;       ///< burst length uniform in [1, max]
  double stall_s = 0.0;             ///< no output for S seconds ...
  double stall_every_s = 0.0;       ///< ... every P seconds (frames due then are not sent)
  double disconnect_after_s = 0.0;  ///< close the pty (device powered off) after S seconds (0: never)
  double reappear_after_s = 0.0;    ///< ... and re-create it S seconds later (device powers up again); repeats
  /// Non-empty: after a reappear, a different unit answers (GET_SERIAL_NUMBER reports this serial).
  std::string reappear_serial;
  double reboot_every_s = 0.0;  ///< the sensor reboots (power-up state, counter restarts) every S s, link kept open
  bool baud_mismatch = false;   ///< the line runs at a wrong baud: every byte out is garbled, host bytes not understood
  double clock_drift_ppm = 0.0;  ///< sensor clock runs fast (+) or slow (-) against real time
  bool affect_replies = false;   ///< also corrupt command replies (default: data frames only)
};

struct SimConfig {
  std::uint64_t seed = 1;
  double rate_hz = 100.0;    ///< sample / stream rate at power-up (any value > 0; SET_STREAM_FREQ is stricter)
  double duration_s = -1.0;  ///< < 0: the profile's own length (static: 60 s); 0: endless (pty only)
  double gravity = 9.80665;  ///< magnitude of g used for the true specific force, m/s^2
  ProfileConfig profile;
  TriadConfig acc, gyr;
  TemperatureConfig temperature;
  DeviceConfig device;
  FaultConfig faults;
};

/// Defaults: IG1 noise figures and small realistic T/K/b errors.
SimConfig default_config();

/// Applies a YAML document on top of cfg, all or nothing (cfg is unchanged on error), then validate()s the result.
/// Unknown keys, wrong types and out-of-range values fail with source, line, column and key ("sim.yaml:3:18:
/// acc.noise_density: expected a number, got 'abc'"; a range error without a line when the key is not in the text).
Status apply_yaml(const std::string& yaml_text, SimConfig& cfg, const std::string& source = "config");
/// default_config() + the file; errors as apply_yaml's, or "<path>: cannot open for reading: <reason>".
Expected<SimConfig> load_sim_config(const std::string& path);
/// Effective configuration as YAML (round-trips through apply_yaml). Numbers as text::yaml_number: shortest
/// round-trip text that PyYAML reads as a float.
std::string to_yaml(const SimConfig& cfg);
/// Checks ranges (rates > 0, T unit diagonal, strings <= 24 chars, ...); the error names the key
/// ("acc.K[1]: scale must be non-zero").
Status validate(const SimConfig& cfg);

}  // namespace imurt::sim
