// Test-only generator of IMU rate noise with known truth, six axes (gyro x,y,z, acc x,y,z):
//   white noise N (discrete std N / sqrt(dt)), bias random walk K (step std K sqrt(dt)),
//   bias instability B as flicker approximated by Gauss-Markov processes with correlation times 0.1 s .. 1e4 s,
//   half a decade apart, each of variance B^2 ln(sqrt(10)) / pi (sum of Lorentzians -> two-sided PSD B^2 / (2 pi f);
//   Allan plateau 0.664 B within 0.5% for tau in 1..300 s),
//   quantisation Q as white phase (angle) error: y += (e_k - e_{k-1}) / dt, e uniform of width Q sqrt(12).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "imurt/allan/accumulator.hpp"

namespace imurt::allan::test {

struct AxisTruth {
  double N = 0, K = 0, B = 0, Q = 0;
  double bias = 0;  ///< constant offset (AVAR ignores it)
};

/// IG1 figures: gyro N 2.35e-4 rad/s/sqrt(Hz), K 9.5e-6 rad/s^2/sqrt(Hz); acc N 9.1e-3, K 1.98e-4.
inline std::array<AxisTruth, kAxes> ig1_truth() {
  std::array<AxisTruth, kAxes> t{};
  for (int a = 0; a < 3; ++a) t[a] = {2.35e-4, 9.5e-6, 0, 0, 0.01 * (a + 1)};
  for (int a = 3; a < 6; ++a) t[a] = {9.1e-3, 1.98e-4, 0, 0, a == 5 ? 9.81 : 0.05};
  return t;
}

class NoiseGen {
 public:
  NoiseGen(std::uint64_t seed, double dt, const std::array<AxisTruth, kAxes>& truth) : dt_(dt), truth_(truth) {
    s_[0] = splitmix(seed);
    s_[1] = splitmix(s_[0]);
    s_[2] = splitmix(s_[1]);
    s_[3] = splitmix(s_[2]);
    const double r = std::sqrt(10.0);
    for (double tc = 0.1; tc <= 1.0001e4; tc *= r) {
      gm_a_.push_back(std::exp(-dt / tc));
    }
    const double gm_var_per_b2 = std::log(r) / 3.14159265358979323846;
    for (int a = 0; a < kAxes; ++a) {
      const double sd = truth[a].B * std::sqrt(gm_var_per_b2);
      gm_[a].resize(gm_a_.size());
      gm_q_[a].resize(gm_a_.size());
      for (std::size_t k = 0; k < gm_a_.size(); ++k) {
        gm_q_[a][k] = sd * std::sqrt(1.0 - gm_a_[k] * gm_a_[k]);
        gm_[a][k] = sd * gauss();  // stationary start
      }
      e_prev_[a] = quant_err(a);
    }
  }

  AxisArray next() {
    AxisArray y{};
    for (int a = 0; a < kAxes; ++a) {
      const AxisTruth& t = truth_[a];
      double v = t.bias + rw_[a] + t.N / std::sqrt(dt_) * gauss();
      rw_[a] += t.K * std::sqrt(dt_) * gauss();
      if (t.B > 0)
        for (std::size_t k = 0; k < gm_a_.size(); ++k) {
          gm_[a][k] = gm_a_[k] * gm_[a][k] + gm_q_[a][k] * gauss();
          v += gm_[a][k];
        }
      if (t.Q > 0) {
        const double e = quant_err(a);
        v += (e - e_prev_[a]) / dt_;
        e_prev_[a] = e;
      }
      y[a] = v;
    }
    return y;
  }

 private:
  static std::uint64_t splitmix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t next_u64() {  // xoshiro256**
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }  // [0, 1)
  double gauss() {  // Marsaglia polar method, both values used
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u, v, q;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      q = u * u + v * v;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    spare_ = v * f;
    have_spare_ = true;
    return u * f;
  }
  double quant_err(int a) { return truth_[a].Q > 0 ? (uniform() - 0.5) * truth_[a].Q * std::sqrt(12.0) : 0.0; }

  double dt_;
  std::array<AxisTruth, kAxes> truth_;
  std::uint64_t s_[4]{};
  bool have_spare_ = false;
  double spare_ = 0;
  AxisArray rw_{}, e_prev_{};
  std::vector<double> gm_a_;
  std::array<std::vector<double>, kAxes> gm_, gm_q_;
};

}  // namespace imurt::allan::test
