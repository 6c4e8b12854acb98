#include "imurt/sim/generator.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "imurt/core/types.hpp"

namespace imurt::sim {

double effective_duration(const SimConfig& cfg, const MotionProfile& profile) noexcept {
  return cfg.duration_s >= 0 ? cfg.duration_s : profile.duration();
}

Generator::Generator(const SimConfig& cfg, bool with_gyro2)
    : cfg_(cfg),
      profile_(cfg.profile, cfg.gravity, cfg.seed),
      acc_(cfg.acc, derive_seed(cfg.seed, 1)),
      gyr_(cfg.gyr, derive_seed(cfg.seed, 2)),
      gyr2_(cfg.gyr, derive_seed(cfg.seed, 3)),
      with_gyro2_(with_gyro2),
      rate_(cfg.rate_hz),
      duration_(effective_duration(cfg, profile_)) {
  total_ = duration_ > 0 ? static_cast<std::uint64_t>(std::llround(duration_ * rate_)) : 0;
}

double Generator::temperature_at(double t) const noexcept {
  const TemperatureConfig& tc = cfg_.temperature;
  return tc.end_c + (tc.start_c - tc.end_c) * std::exp(-t / tc.time_constant_s);
}

double Generator::next_time() const noexcept {
  return seg_t0_ + static_cast<double>(index_ - seg_index0_) / rate_;
}

void Generator::set_rate(double hz) noexcept {
  if (!(hz > 0) || hz == rate_) return;
  seg_t0_ = next_time();
  seg_index0_ = index_;
  rate_ = hz;
}

bool Generator::next(TrueSample& truth, RawSample& raw) noexcept {
  const double t = next_time();
  if (duration_ > 0 && t >= duration_ - 0.5 / rate_) return false;
  truth.index = index_;
  truth.t = t;
  profile_.at(t, truth.motion);
  truth.temperature_c = temperature_at(t);
  const double dtemp = truth.temperature_c - cfg_.temperature.ref_c;
  // Nominal interval: white-noise std and random-walk step of this sample.
  const double dt = 1.0 / rate_;
  raw.acc = acc_.sample(truth.motion.acc, dt, dtemp);
  raw.gyr = gyr_.sample(truth.motion.gyr, dt, dtemp);
  if (with_gyro2_) raw.gyr2 = gyr2_.sample(truth.motion.gyr, dt, dtemp);
  ++index_;
  return true;
}

namespace {
double saturate(double v, double range) noexcept {
  return std::clamp(v, -range, range);
}
double round16(double v, double scale) noexcept {
  const double c = std::clamp(std::nearbyint(v * scale), -32768.0, 32767.0);
  return c / scale;
}
}  // namespace

Eigen::Vector3d acc_to_wire(const Eigen::Vector3d& acc_mps2, const WireSettings& w) noexcept {
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    g(i) = saturate(acc_mps2(i) / kStandardGravity, static_cast<double>(w.acc_range_g));
    g(i) = w.precision32 ? static_cast<double>(static_cast<float>(g(i))) : round16(g(i), 1000.0);
  }
  return g;
}

Eigen::Vector3d gyr_to_wire(const Eigen::Vector3d& gyr_rads, const WireSettings& w, bool gyro_i) noexcept {
  const double range = w.radians ? w.gyr_range_dps * kDegToRad : static_cast<double>(w.gyr_range_dps);
  const double scale = w.radians ? (gyro_i ? static_cast<double>(w.gyr_i_rad_scale16) : 100.0) : 10.0;
  Eigen::Vector3d o;
  for (int i = 0; i < 3; ++i) {
    o(i) = saturate(w.radians ? gyr_rads(i) : gyr_rads(i) / kDegToRad, range);
    o(i) = w.precision32 ? static_cast<double>(static_cast<float>(o(i))) : round16(o(i), scale);
  }
  return o;
}

Eigen::Vector3d acc_from_wire(const Eigen::Vector3d& acc_g) noexcept {
  Eigen::Vector3d o;
  for (int i = 0; i < 3; ++i) o(i) = static_cast<float>(acc_g(i)) * kStandardGravity;
  return o;
}

Eigen::Vector3d gyr_from_wire(const Eigen::Vector3d& v, const WireSettings& w) noexcept {
  Eigen::Vector3d o;
  for (int i = 0; i < 3; ++i)
    o(i) = w.radians ? double(static_cast<float>(v(i))) : static_cast<float>(v(i)) * kDegToRad;
  return o;
}

CsvFile::~CsvFile() {
  if (f_) std::fclose(f_);
}

bool CsvFile::open(const std::string& path, const char* header, std::string& err) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) {
    err = path + ": cannot open for writing: " + std::strerror(errno);
    return false;
  }
  path_ = path;
  std::setvbuf(f_, nullptr, _IOFBF, 1 << 20);
  std::fputs(header, f_);
  return true;
}

bool CsvFile::close(std::string& err) {
  if (!f_) return true;
  const bool bad = std::ferror(f_) != 0;
  const int rc = std::fclose(f_);
  f_ = nullptr;
  if (bad || rc != 0) {
    err = path_ + ": write failed";
    return false;
  }
  return true;
}

bool MotionCsvWriter::open(const std::string& path, std::string& err) {
  return file_.open(path, "t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,qw,qx,qy,qz,pose,static,temp_c\n", err);
}

void MotionCsvWriter::write(const TrueSample& s) {
  std::FILE* f = file_.get();
  if (!f) return;
  const auto& m = s.motion;
  std::fprintf(f, "%.9f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.12g,%.12g,%.12g,%.12g,%d,%d,%.4f\n", s.t, m.acc(0), m.acc(1),
               m.acc(2), m.gyr(0), m.gyr(1), m.gyr(2), m.q.w(), m.q.x(), m.q.y(), m.q.z(), m.pose, m.is_static ? 1 : 0,
               s.temperature_c);
}

}  // namespace imurt::sim
