// Sensor error model of one triad, in the corrector's convention (imurt/calib/model.hpp): the corrector computes
// a = T K (raw - b), so the sensor produces  raw_k = (T K)^-1 a_k + b + beta_k + g_k + c (temp_k - ref) + N/sqrt(dt)
// w_k with the bias random walk beta_{k+1} = beta_k + K sqrt(dt) v_k (beta_0 = 0), optional Gauss-Markov terms g_{k+1}
// = phi g_k + sigma sqrt(1 - phi^2) n_k, phi = exp(-dt / tau), and an optional quantisation step. SI units. Not
// thread-safe: one instance per generator thread.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "imurt/sim/config.hpp"
#include "imurt/sim/random.hpp"

namespace imurt::sim {

/// ADEV peak of a first-order Gauss-Markov process relative to its std sigma (at tau ~ 1.89 tau_c).
inline constexpr double kGaussMarkovAdevPeak = 0.6183;
/// Flicker-floor plateau of the Allan deviation, sigma = 0.664 B (calibration-notes.md section 4).
inline constexpr double kFlickerPlateau = 0.664;

class TriadErrorModel {
 public:
  TriadErrorModel(const TriadConfig& cfg, std::uint64_t seed);

  /// Raw measurement of the true value a (sensor frame, SI) for a sample dt seconds after the previous one.
  /// temp_delta = temperature - ref, degC. Advances the random processes by one step.
  Eigen::Vector3d sample(const Eigen::Vector3d& a, double dt, double temp_delta) noexcept;

  /// Deterministic part only: (T K)^-1 a + b.
  [[nodiscard]] Eigen::Vector3d ideal(const Eigen::Vector3d& a) const noexcept { return m_inv_ * a + cfg_.b; }
  /// Total bias of the last sample: b + random walk + Gauss-Markov + temperature drift.
  [[nodiscard]] const Eigen::Vector3d& last_bias() const noexcept { return last_bias_; }
  [[nodiscard]] const TriadConfig& config() const noexcept { return cfg_; }

 private:
  void set_dt(double dt) noexcept;
  TriadConfig cfg_;
  Eigen::Matrix3d m_inv_;
  Rng rng_;
  Eigen::Vector3d rw_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> gm_;  // state per Gauss-Markov term
  std::vector<double> gm_sigma_, gm_phi_, gm_drive_;
  Eigen::Vector3d last_bias_ = Eigen::Vector3d::Zero();
  double dt_ = -1, white_std_ = 0, rw_step_ = 0;
};

}  // namespace imurt::sim
