// bench_allan: cost of the Allan accumulator on the 2 h x 400 Hz x 6-axis case, of the fit, and of the online
// consumer's per-sample path (ring pop + accumulate) => share of a core at 1 kHz.
// Usage: bench_allan [seconds=7200] [rate_hz=400]. Prints figures; docs/allan.md quotes them.
// The CLI end to end (parsing included) is timed separately: see docs/allan.md ("Figures").
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "../../tests/support/noise_gen.hpp"
#include "imurt/allan/analysis.hpp"
#include "imurt/core/types.hpp"
#include "imurt/ring/spsc_ring.hpp"

using namespace imurt;
// CPU time of the calling thread: on a shared, loaded machine wall time measures the neighbours, not this code.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
};

static double seconds_since(double t0) {
  return Clock::now() - t0;
}

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 7200;
  const double rate = argc > 2 ? std::atof(argv[2]) : 400;
  const auto n = static_cast<std::uint64_t>(seconds * rate);
  allan::test::NoiseGen gen(1, 1 / rate, allan::test::ig1_truth());
  // Generate in chunks so the timed loop sees only the accumulator (the generator costs more than it does).
  constexpr std::size_t kChunk = 1 << 16;
  std::vector<allan::AxisArray> chunk(kChunk);
  allan::AllanAccumulator acc;
  double t_acc = 0;
  for (std::uint64_t done = 0; done < n;) {
    const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, n - done));
    for (std::size_t i = 0; i < m; ++i) chunk[i] = gen.next();
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < m; ++i) acc.add(chunk[i]);
    t_acc += seconds_since(t0);
    done += m;
  }
  allan::AllanSums sums;
  acc.copy_sums(sums);
  const auto t1 = Clock::now();
  const allan::AllanResult r = allan::analyze_sums(sums, 1 / rate, {});
  const double t_fit = seconds_since(t1);
  std::printf(
      "(thread CPU time)\nbatch accumulator: %llu samples x 6 axes in %.3f s = %.1f ns/sample; state %zu bytes\n",
      static_cast<unsigned long long>(n), t_acc, t_acc * 1e9 / static_cast<double>(n), acc.memory_bytes());
  std::printf("curve + fit (6 axes, %zu points): %.1f ms\n", r.curve.points.size(), t_fit * 1e3);

  // Online consumer path: pop from the SpscRing + convert + accumulate, measured in one thread (the
  // consumer's work).
  imurt::ring::SpscRing<ImuSample> ring(4096);
  allan::AllanAccumulator online;
  ImuSample s;
  s.flags = kFlagAcc | kFlagGyr;
  allan::AxisArray y{};
  const std::uint64_t m = std::min<std::uint64_t>(n, 2'000'000);
  double t_online = 0;
  for (std::uint64_t done = 0; done < m;) {
    const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(4096, m - done));
    for (std::size_t i = 0; i < k; ++i) {
      const allan::AxisArray v = gen.next();
      for (int j = 0; j < 3; ++j) {
        s.gyr[j] = static_cast<float>(v[j]);
        s.acc[j] = static_cast<float>(v[3 + j]);
      }
      if (!ring.try_push(s)) return 1;
    }
    const auto t0 = Clock::now();
    ImuSample o;
    while (ring.try_pop(o)) {
      for (int j = 0; j < 3; ++j) {
        y[j] = o.gyr[j];
        y[3 + j] = o.acc[j];
      }
      online.add(y);
    }
    t_online += seconds_since(t0);
    done += k;
  }
  const double ns = t_online * 1e9 / static_cast<double>(m);
  std::printf("online consumer (pop + accumulate): %.1f ns/sample => %.4f%% of a core at 1 kHz\n", ns,
              ns * 1000 / 1e9 * 100);
  std::printf(
      "check: gyro x N = %.4e (truth 2.35e-4), K = %s%.4e (truth 9.5e-6)\n", r.fits[0].p[allan::kTermN].value,
      r.fits[0].p[allan::kTermK].determinable ? "" : "n/d, < ",
      r.fits[0].p[allan::kTermK].determinable ? r.fits[0].p[allan::kTermK].value : r.fits[0].p[allan::kTermK].upper);
  return 0;
}
