// Fixed-point corrector: accuracy vs a long-double reference, the no-overflow bound, unbiased rounding, saturation,
// bit-exact determinism, and the ImuSample path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "imurt/corrector/fixed_corrector.hpp"
#include "sample_calibration.hpp"

using namespace imurt;
using namespace imurt::corrector;

namespace {

// 128-bit integers as the overflow-free reference of the int64 accumulation (GCC extension).
__extension__ typedef __int128 i128;
using Counts = std::array<std::int16_t, 3>;
using Out = std::array<std::int32_t, 3>;

// Exact (long double) corrected value in output LSB: sum_j Mq_ij (c_j - bc_j).
std::array<long double, 3> reference(const TriadModel& m, double q, double lsb, const Counts& c) {
  std::array<long double, 3> r{};
  for (int i = 0; i < 3; ++i) {
    long double s = 0;
    for (int j = 0; j < 3; ++j) {
      const long double mq =
          static_cast<long double>(m.T(i, j)) * static_cast<long double>(m.K(j)) * q / static_cast<long double>(lsb);
      s += mq * (static_cast<long double>(c[static_cast<std::size_t>(j)]) - static_cast<long double>(m.b(j)) / q);
    }
    r[static_cast<std::size_t>(i)] = s;
  }
  return r;
}

// A realistic random calibration in SI input units: misalignment up to 2%, scale +-10%, bias up to ~1000 counts.
ImuCalibration random_calibration(std::mt19937_64& rng, const WireScales& w) {
  std::uniform_real_distribution<double> mis(-0.02, 0.02), sc(0.9, 1.1), bias(-1000, 1000);
  ImuCalibration cal;
  for (TriadModel* m : {&cal.acc, &cal.gyr}) {
    const double q = m == &cal.acc ? w.acc_si_per_count : w.gyr_si_per_count;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m->T(r, c) = r == c ? 1.0 : mis(rng);
    for (int i = 0; i < 3; ++i) {
      m->K(i) = sc(rng);
      m->b(i) = bias(rng) * q;
    }
  }
  return cal;
}

Counts random_counts(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> d(-32768, 32767);
  return {static_cast<std::int16_t>(d(rng)), static_cast<std::int16_t>(d(rng)), static_cast<std::int16_t>(d(rng))};
}

long double max_err(const FixedCorrector& fc, const ImuCalibration& cal, const WireScales& w, const Counts& c) {
  Out a, g;
  fc.correct_acc(c, a);
  fc.correct_gyr(c, g);
  const auto ra = reference(cal.acc, w.acc_si_per_count, kFixedAccLsb, c);
  const auto rg = reference(cal.gyr, w.gyr_si_per_count, kFixedGyrLsb, c);
  long double e = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    e = std::max(e, std::fabs(static_cast<long double>(a[i]) - ra[i]));
    e = std::max(e, std::fabs(static_cast<long double>(g[i]) - rg[i]));
  }
  return e;
}

const WireScales kScalesSets[] = {
    WireScales{},                             // acc 1000/g, gyro 10/deg/s
    WireScales::lpbus(1000.0, 100.0, true),   // gyro 100 per rad/s
    WireScales::lpbus(1000.0, 1000.0, true),  // gyro 1000 per rad/s
};

}  // namespace

TEST(FixedCorrector, WithinHalfLsbOfReferenceOnRandomInputs) {
  std::mt19937_64 rng(12345);
  for (const WireScales& w : kScalesSets) {
    for (int k = 0; k < 20; ++k) {
      const ImuCalibration cal = random_calibration(rng, w);
      const Status fits = FixedCorrector::check(cal, w);
      ASSERT_TRUE(fits) << fits.error().message;
      const FixedCorrector fc(cal, w);
      ASSERT_TRUE(fc.valid());
      long double worst = 0;
      for (int i = 0; i < 5000; ++i) worst = std::max(worst, max_err(fc, cal, w, random_counts(rng)));
      EXPECT_LE(worst, 2.0L);    // the requirement
      EXPECT_LE(worst, 0.505L);  // what the error analysis in the header promises
    }
  }
}

TEST(FixedCorrector, FullScaleCorners) {
  std::mt19937_64 rng(777);
  const std::int16_t vals[] = {-32768, -32767, -1, 0, 1, 32766, 32767};
  for (const WireScales& w : kScalesSets) {
    const ImuCalibration cal = random_calibration(rng, w);
    const FixedCorrector fc(cal, w);
    ASSERT_TRUE(fc.valid());
    for (auto x : vals)
      for (auto y : vals)
        for (auto z : vals) EXPECT_LE(max_err(fc, cal, w, Counts{x, y, z}), 0.505L) << x << " " << y << " " << z;
  }
}

TEST(FixedCorrector, NoOverflowAtTheCoefficientBounds) {
  // The worst calibration check() admits: every |Mq_ij| = 2^15 - 1 and every |bc_j| = 2^16, with signs chosen so that
  // products add up. The int64 accumulation must equal a 128-bit one and stay below the proven 2^(34+F).
  WireScales w;
  const double q = w.acc_si_per_count;
  for (int sign : {1, -1}) {
    ImuCalibration cal;
    cal.acc.T << 1, 1, -1, -1, 1, 1, 1, -1, 1;
    // (just inside the bounds: K q / L and b / q are not exact in binary)
    cal.acc.K.setConstant((FixedCorrector::kMaxCoeff - 1e-6) * kFixedAccLsb / q);
    const double bmax = (FixedCorrector::kMaxBiasCounts - 1e-6) * q;
    cal.acc.b << -sign * bmax, -sign * bmax, sign * bmax;
    const Status fits = FixedCorrector::check(cal, w);
    ASSERT_TRUE(fits) << fits.error().message;
    const FixedCorrector fc(cal, w);
    ASSERT_TRUE(fc.valid());
    const auto& co = fc.acc_coefficients();
    const i128 bound = static_cast<i128>(1) << (34 + FixedCorrector::kFrac);
    const std::int16_t ext[] = {-32768, 32767};
    for (auto x : ext)
      for (auto y : ext)
        for (auto z : ext) {
          const Counts c{x, y, z};
          Out out;
          fc.correct_acc(c, out);
          for (int r = 0; r < 3; ++r) {
            const i128 wide = static_cast<i128>(co.m[3 * r]) * x + static_cast<i128>(co.m[3 * r + 1]) * y +
                              static_cast<i128>(co.m[3 * r + 2]) * z - co.o[r];
            ASSERT_LT(wide < 0 ? -wide : wide, bound);
            const i128 rounded = (wide + FixedCorrector::kHalf) >> FixedCorrector::kFrac;
            const i128 lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
            const i128 expect = rounded < lo ? lo : (rounded > hi ? hi : rounded);
            EXPECT_EQ(static_cast<i128>(out[static_cast<std::size_t>(r)]), expect);
          }
        }
  }
  // One step beyond the bounds is refused, with a message naming the element.
  ImuCalibration big;
  big.gyr.K.setConstant(40000.0 * kFixedGyrLsb / w.gyr_si_per_count);
  const Status too_big = FixedCorrector::check(big, w);
  ASSERT_FALSE(too_big);
  EXPECT_NE(too_big.error().message.find("gyroscope"), std::string::npos) << too_big.error().message;
  EXPECT_NE(too_big.error().message.find("(T K)[0][0]"), std::string::npos) << too_big.error().message;
  ImuCalibration far;
  far.acc.b(1) = 70000.0 * q;
  const Status too_far = FixedCorrector::check(far, w);
  ASSERT_FALSE(too_far);
  EXPECT_NE(too_far.error().message.find("accelerometer: b[1]"), std::string::npos) << too_far.error().message;
  EXPECT_FALSE(FixedCorrector(far, w).valid());
}

TEST(FixedCorrector, SaturatesInsteadOfWrapping) {
  WireScales w;
  ImuCalibration cal;
  const double q = w.gyr_si_per_count;
  cal.gyr.K.setConstant((FixedCorrector::kMaxCoeff - 1e-6) * kFixedGyrLsb / q);
  cal.gyr.b.setConstant(-(FixedCorrector::kMaxBiasCounts - 1e-6) * q);
  const FixedCorrector fc(cal, w);
  ASSERT_TRUE(fc.valid());
  Out out;
  // 32767 * (32767 + 65536) ~ 3.2e9 > INT32_MAX; the other two axes stay in range.
  const Counts c{32767, 0, -32768};
  fc.correct_gyr(c, out);
  auto ref = reference(cal.gyr, q, kFixedGyrLsb, c);
  EXPECT_GT(ref[0], static_cast<long double>(std::numeric_limits<std::int32_t>::max()));
  EXPECT_EQ(out[0], std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(out[1], std::llround(ref[1]));
  EXPECT_EQ(out[2], std::llround(ref[2]));
  cal.gyr.b = -cal.gyr.b;
  const FixedCorrector fc2(cal, w);
  const Counts c2{-32768, 0, 0};
  fc2.correct_gyr(c2, out);
  ref = reference(cal.gyr, q, kFixedGyrLsb, c2);
  EXPECT_LT(ref[0], static_cast<long double>(std::numeric_limits<std::int32_t>::min()));
  EXPECT_EQ(out[0], std::numeric_limits<std::int32_t>::min());
}

TEST(FixedCorrector, RoundingIsUnbiased) {
  // Mean of (fixed - exact) over many random inputs ~ 0; a truncating corrector would sit near -0.5 LSB.
  std::mt19937_64 rng(4242);
  const WireScales w;
  const ImuCalibration cal = random_calibration(rng, w);
  const FixedCorrector fc(cal, w);
  long double sum = 0, sum_trunc = 0;
  const int n = 200000;
  const auto& co = fc.acc_coefficients();
  for (int i = 0; i < n; ++i) {
    const Counts c = random_counts(rng);
    Out out;
    fc.correct_acc(c, out);
    const auto ref = reference(cal.acc, w.acc_si_per_count, kFixedAccLsb, c);
    const std::int64_t acc = co.m[0] * c[0] + co.m[1] * c[1] + co.m[2] * c[2] - co.o[0];
    sum += static_cast<long double>(out[0]) - ref[0];
    sum_trunc += static_cast<long double>(acc >> FixedCorrector::kFrac) - ref[0];
  }
  const long double mean = sum / n, mean_trunc = sum_trunc / n;
  // Uniform rounding error has std 1/sqrt(12) ~ 0.29 LSB: the mean's std is 0.29/sqrt(n) ~ 6.5e-4.
  EXPECT_LT(std::fabs(mean), 0.004L) << static_cast<double>(mean);
  EXPECT_NEAR(static_cast<double>(mean_trunc), -0.5, 0.01);
}

TEST(FixedCorrector, BitExactAcrossRuns) {
  // Fixed calibration and a deterministic input sequence (LCG): the FNV-1a hash of every int32 output is a constant.
  // The constant was computed once from this deterministic input; any change of the arithmetic changes it.
  auto run = [] {
    const FixedCorrector fc(imurt::test::full_calibration(), WireScales{});
    std::uint64_t h = 1469598103934665603ULL;
    std::uint32_t x = 2463534242u;
    auto next = [&] {
      x = x * 1664525u + 1013904223u;
      return static_cast<std::int16_t>(x >> 16);
    };
    for (int i = 0; i < 20000; ++i) {
      const Counts c{next(), next(), next()};
      Out a, g;
      fc.correct_acc(c, a);
      fc.correct_gyr(c, g);
      for (std::int32_t v : {a[0], a[1], a[2], g[0], g[1], g[2]}) {
        const auto u = static_cast<std::uint32_t>(v);
        for (int b = 0; b < 4; ++b) {
          h ^= (u >> (8 * b)) & 0xFFu;
          h *= 1099511628211ULL;
        }
      }
    }
    return h;
  };
  const std::uint64_t h1 = run(), h2 = run();
  EXPECT_EQ(h1, h2);
  EXPECT_EQ(h1, 0x231acc4c4043ee25ULL) << "hash 0x" << std::hex << h1;
}

TEST(FixedCorrector, SamplePathMatchesFloatPath) {
  std::mt19937_64 rng(99);
  const WireScales w;
  const ImuCalibration cal = random_calibration(rng, w);
  const FixedCorrector fixed(cal, w);
  const FloatCorrector flt(cal);
  for (int i = 0; i < 2000; ++i) {
    ImuSample s;
    s.flags = kFlagAcc | kFlagGyr | kFlagRawCounts;
    s.acc_counts = random_counts(rng);
    s.gyr_counts = random_counts(rng);
    for (std::size_t k = 0; k < 3; ++k) {
      s.acc[k] = static_cast<float>(s.acc_counts[k] * w.acc_si_per_count);
      s.gyr[k] = static_cast<float>(s.gyr_counts[k] * w.gyr_si_per_count);
    }
    ImuSample f = s, x = s;
    flt(f);
    fixed(x);
    EXPECT_EQ(x.flags & (kFlagCorrected | kFlagFixedPoint), kFlagCorrected | kFlagFixedPoint);
    EXPECT_EQ(f.flags & kFlagFixedPoint, 0u);
    EXPECT_EQ(x.acc_counts, s.acc_counts);  // the raw counts stay
    for (std::size_t k = 0; k < 3; ++k) {
      // Float path error is ~1e-7 relative; the fixed one 0.5 LSB plus the float conversion.
      EXPECT_NEAR(x.acc[k], f.acc[k], 1e-5 * std::max(1.0f, std::fabs(f.acc[k]))) << i;
      EXPECT_NEAR(x.gyr[k], f.gyr[k], 1e-5 * std::max(1.0f, std::fabs(f.gyr[k]))) << i;
    }
  }
  // Without counts (32-bit float mode) the float path runs.
  ImuSample s;
  s.flags = kFlagAcc | kFlagGyr;
  s.acc = {1.f, 2.f, 9.8f};
  ImuSample f = s, x = s;
  flt(f);
  fixed(x);
  EXPECT_EQ(x.flags & kFlagFixedPoint, 0u);
  EXPECT_NE(x.flags & kFlagCorrected, 0u);
  EXPECT_EQ(x.acc, f.acc);
  EXPECT_EQ(x.gyr, f.gyr);
}

TEST(FixedCorrector, IdentityAndWireScales) {
  const FixedCorrector id;
  ASSERT_TRUE(id.valid());
  Out out;
  id.correct_acc(Counts{1000, -1000, 0}, out);  // +-1 g
  EXPECT_EQ(out[0], static_cast<std::int32_t>(std::llround(kStandardGravity / kFixedAccLsb)));
  EXPECT_EQ(out[1], -out[0]);
  EXPECT_EQ(out[2], 0);
  id.correct_gyr(Counts{10, 0, 0}, out);  // 1 deg/s
  EXPECT_EQ(out[0], static_cast<std::int32_t>(std::llround(kDegToRad / kFixedGyrLsb)));
  const WireScales r = WireScales::lpbus(1000.0, 100.0, true);
  EXPECT_DOUBLE_EQ(r.gyr_si_per_count, 0.01);
  EXPECT_DOUBLE_EQ(r.acc_si_per_count, kStandardGravity / 1000.0);
  const WireScales d = WireScales::lpbus(1000.0, 10.0, false);
  EXPECT_DOUBLE_EQ(d.gyr_si_per_count, kDegToRad / 10.0);
}
