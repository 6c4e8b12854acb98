// In-process sample generator: motion profile -> true specific force / angular rate -> error model -> raw SI values,
// at a fixed rate. Deterministic for a seed. ~100 ns per sample; not thread-safe (one per thread).
//
//   imurt::sim::SimConfig cfg = imurt::sim::default_config();
//   cfg.profile.type = imurt::sim::ProfileType::kMultiPose;
//   imurt::sim::Generator gen(cfg);
//   imurt::sim::TrueSample t; imurt::sim::RawSample r;
//   while (gen.next(t, r)) { ... r.acc (m/s^2), r.gyr (rad/s), t.motion.acc, t.motion.gyr ... }
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <string>

#include "imurt/sim/config.hpp"
#include "imurt/sim/error_model.hpp"
#include "imurt/sim/motion.hpp"

namespace imurt::sim {

struct TrueSample {
  std::uint64_t index = 0;  ///< sample number from 0
  double t = 0;             ///< s since the start (sensor clock)
  TrueMotion motion;        ///< true attitude, specific force (m/s^2), angular rate (rad/s), pose, static flag
  double temperature_c = 25;
};

/// What the sensor measures, before conversion to wire units. SI, sensor frame.
struct RawSample {
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< m/s^2
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();   ///< rad/s (gyro I)
  Eigen::Vector3d gyr2 = Eigen::Vector3d::Zero();  ///< rad/s (gyro II: same model, independent noise; if enabled)
};

/// Length of a run in seconds: cfg.duration_s when >= 0, else the profile's own length.
double effective_duration(const SimConfig& cfg, const MotionProfile& profile) noexcept;

class Generator {
 public:
  /// with_gyro2: also simulate gyro II (the device needs it; calibration data generation does not).
  explicit Generator(const SimConfig& cfg, bool with_gyro2 = false);

  /// Produces the next sample. Returns false (and produces nothing) once the configured duration is reached;
  /// never stops when the duration is 0 (endless).
  bool next(TrueSample& truth, RawSample& raw) noexcept;

  /// Changes the sample rate from the next sample on (SET_STREAM_FREQ). Time continues seamlessly.
  void set_rate(double hz) noexcept;
  [[nodiscard]] double rate() const noexcept { return rate_; }
  [[nodiscard]] double dt() const noexcept { return 1.0 / rate_; }
  /// Time of the next sample, s.
  [[nodiscard]] double next_time() const noexcept;
  /// Samples a full run yields at the configured rate (0: endless).
  [[nodiscard]] std::uint64_t total_samples() const noexcept { return total_; }
  [[nodiscard]] double duration() const noexcept { return duration_; }
  [[nodiscard]] const MotionProfile& profile() const noexcept { return profile_; }
  [[nodiscard]] const TriadErrorModel& acc_model() const noexcept { return acc_; }
  [[nodiscard]] const TriadErrorModel& gyr_model() const noexcept { return gyr_; }
  [[nodiscard]] const SimConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] double temperature_at(double t) const noexcept;

 private:
  SimConfig cfg_;
  MotionProfile profile_;
  TriadErrorModel acc_, gyr_, gyr2_;
  bool with_gyro2_;
  double rate_;
  double duration_;
  std::uint64_t total_ = 0;
  std::uint64_t index_ = 0;
  std::uint64_t seg_index0_ = 0;  // sample index and time where the current rate started
  double seg_t0_ = 0;
};

/// Generates n samples (0: the configured duration) and calls cb(const TrueSample&, const RawSample&) for each.
template <typename Callback>
std::uint64_t generate(const SimConfig& cfg, std::uint64_t n, Callback&& cb) {
  Generator gen(cfg);
  TrueSample t;
  RawSample r;
  std::uint64_t count = 0;
  while ((n == 0 || count < n) && gen.next(t, r)) {
    cb(static_cast<const TrueSample&>(t), static_cast<const RawSample&>(r));
    ++count;
  }
  return count;
}

// ---- Wire conversion: what the driver decodes from the device's data frame ----------------------------------

/// Wire settings that shape the values (the device's current SET_* state).
struct WireSettings {
  bool precision32 = true;
  bool radians = false;
  std::uint32_t acc_range_g = 16;
  std::uint32_t gyr_range_dps = 2000;
  float gyr_i_rad_scale16 = 100.f;
};

/// Accelerometer in wire units (g): saturated at +-range; in 16-bit mode rounded to 1/1000 g.
Eigen::Vector3d acc_to_wire(const Eigen::Vector3d& acc_mps2, const WireSettings& w) noexcept;
/// Gyroscope I/II in wire units (deg/s or rad/s): saturated at +-range; in 16-bit mode rounded to 1/scale.
Eigen::Vector3d gyr_to_wire(const Eigen::Vector3d& gyr_rads, const WireSettings& w, bool gyro_i) noexcept;
/// Back to SI as the driver does (g -> m/s^2 by kStandardGravity; deg/s -> rad/s), with float32 wire rounding.
Eigen::Vector3d acc_from_wire(const Eigen::Vector3d& acc_g) noexcept;
Eigen::Vector3d gyr_from_wire(const Eigen::Vector3d& gyr_wire, const WireSettings& w) noexcept;

// ---- Ground-truth files --------------------------------------------------------------------------------------

/// CSV of the true motion, one row per sample:
/// t_s,acc_x,acc_y,acc_z (m/s^2),gyr_x,gyr_y,gyr_z (rad/s),qw,qx,qy,qz,pose,static,temp_c
/// A CSV file written through a 1 MiB buffer: open() writes the header line, close() reports a failed write.
class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  bool open(const std::string& path, const char* header, std::string& err);
  bool close(std::string& err);
  [[nodiscard]] std::FILE* get() const noexcept { return f_; }

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

class MotionCsvWriter {
 public:
  bool open(const std::string& path, std::string& err);
  void write(const TrueSample& s);
  bool close(std::string& err) { return file_.close(err); }
  [[nodiscard]] bool is_open() const noexcept { return file_.get() != nullptr; }

 private:
  CsvFile file_;
};

}  // namespace imurt::sim
