#include "imurt/sim/error_model.hpp"

#include <Eigen/LU>
#include <cmath>

namespace imurt::sim {

TriadErrorModel::TriadErrorModel(const TriadConfig& cfg, std::uint64_t seed)
    : cfg_(cfg), m_inv_((cfg.T * cfg.K.asDiagonal()).inverse()), rng_(seed) {
  for (const GaussMarkov& t : cfg_.bias_instability) {
    // sigma chosen so that the ADEV peak of this term equals the flicker plateau 0.664 B.
    const double sigma = kFlickerPlateau * t.B / kGaussMarkovAdevPeak;
    gm_sigma_.push_back(sigma);
    // Start in the stationary distribution, so the statistics do not depend on where a record starts.
    gm_.emplace_back(sigma * rng_.normal(), sigma * rng_.normal(), sigma * rng_.normal());
  }
  gm_phi_.resize(gm_.size());
  gm_drive_.resize(gm_.size());
}

void TriadErrorModel::set_dt(double dt) noexcept {
  dt_ = dt;
  white_std_ = cfg_.noise_density / std::sqrt(dt);
  rw_step_ = cfg_.random_walk * std::sqrt(dt);
  for (std::size_t i = 0; i < gm_.size(); ++i) {
    gm_phi_[i] = std::exp(-dt / cfg_.bias_instability[i].tau);
    gm_drive_[i] = gm_sigma_[i] * std::sqrt(1.0 - gm_phi_[i] * gm_phi_[i]);
  }
}

Eigen::Vector3d TriadErrorModel::sample(const Eigen::Vector3d& a, double dt, double temp_delta) noexcept {
  if (dt != dt_) set_dt(dt);
  Eigen::Vector3d bias = cfg_.b + rw_ + cfg_.temp_coeff * temp_delta;
  for (const auto& g : gm_) bias += g;
  last_bias_ = bias;
  Eigen::Vector3d raw = m_inv_ * a + bias;
  // Draw order is fixed (white, walk, Gauss-Markov) so a seed always gives the same sequence.
  if (white_std_ > 0)
    for (int i = 0; i < 3; ++i) raw(i) += white_std_ * rng_.normal();
  if (rw_step_ > 0)
    for (int i = 0; i < 3; ++i) rw_(i) += rw_step_ * rng_.normal();
  for (std::size_t k = 0; k < gm_.size(); ++k)
    for (int i = 0; i < 3; ++i) gm_[k](i) = gm_phi_[k] * gm_[k](i) + gm_drive_[k] * rng_.normal();
  if (cfg_.quantization > 0)
    for (int i = 0; i < 3; ++i) raw(i) = cfg_.quantization * std::nearbyint(raw(i) / cfg_.quantization);
  return raw;
}

}  // namespace imurt::sim
