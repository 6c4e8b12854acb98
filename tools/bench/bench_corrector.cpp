// Corrector cost per sample (both triads), float vs fixed point side by side; and reader throughput on text.
// Run: build/tools/bench/bench_corrector [--benchmark_filter=Corrector]
// The per-sample figure is the "ns_per_sample" counter; each iteration corrects a copy of one of 4096 samples
// (the copy is part of both figures, as it is in the real-time loop's ring pop).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/readers/readers.hpp"
#include "sample_calibration.hpp"

using namespace imurt;
using namespace imurt::corrector;
using namespace imurt::readers;

namespace {

std::vector<ImuSample> bench_samples(std::size_t n) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> d(-32768, 32767);
  const WireScales w;
  std::vector<ImuSample> v(n);
  for (auto& s : v) {
    s.flags = kFlagAcc | kFlagGyr | kFlagRawCounts;
    for (std::size_t k = 0; k < 3; ++k) {
      s.acc_counts[k] = static_cast<std::int16_t>(d(rng));
      s.gyr_counts[k] = static_cast<std::int16_t>(d(rng));
      s.acc[k] = static_cast<float>(s.acc_counts[k] * w.acc_si_per_count);
      s.gyr[k] = static_cast<float>(s.gyr_counts[k] * w.gyr_si_per_count);
    }
  }
  return v;
}

template <typename Corrector>
void run_corrector(benchmark::State& state, const Corrector& corr) {
  const auto src = bench_samples(4096);
  std::size_t i = 0;
  for (auto _ : state) {
    ImuSample s = src[i];
    corr(s);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & 4095;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["ns_per_sample"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Corrector_Float(benchmark::State& state) {
  const FloatCorrector corr(test::full_calibration());
  run_corrector(state, corr);
}
BENCHMARK(BM_Corrector_Float);

// The scalar form of the float corrector (the reference the vector form is tested against), for comparison.
void BM_Corrector_FloatScalar(benchmark::State& state) {
  const FloatCorrector corr(test::full_calibration());
  run_corrector(state, [&corr](ImuSample& s) noexcept { corr.correct_scalar(s); });
}
BENCHMARK(BM_Corrector_FloatScalar);

void BM_Corrector_Fixed(benchmark::State& state) {
  const FixedCorrector corr(test::full_calibration(), WireScales{});
  if (!corr.valid()) state.SkipWithError("calibration outside the fixed-point bounds");
  run_corrector(state, corr);
}
BENCHMARK(BM_Corrector_Fixed);

// Baseline: the copy alone, to read the correctors' own cost as the difference.
void BM_Corrector_CopyOnly(benchmark::State& state) {
  run_corrector(state, [](ImuSample&) noexcept {});
}
BENCHMARK(BM_Corrector_CopyOnly);

// ---- reader throughput: imu_tk text (two files) and EuRoC CSV, 200k rows each, written once to /tmp.

std::string bench_file(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("imurt_bench_") + name)).string();
}

void write_text_files(std::size_t rows) {
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> d(0, 65535);
  std::FILE* a = std::fopen(bench_file("acc.txt").c_str(), "w");
  std::FILE* g = std::fopen(bench_file("gyr.txt").c_str(), "w");
  std::FILE* e = std::fopen(bench_file("imu.csv").c_str(), "w");
  if (!a || !g || !e) std::abort();
  std::fprintf(e,
               "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
               "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n");
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) * 0.0025;
    // imu_tk's own layout: %.7e, space padded.
    std::fprintf(a, "   %.7e   %.7e   %.7e   %.7e\n", t, double(d(rng)), double(d(rng)), double(d(rng)));
    std::fprintf(g, "   %.7e   %.7e   %.7e   %.7e\n", t, double(d(rng)), double(d(rng)), double(d(rng)));
    std::fprintf(e, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(i) * 2'500'000LL,
                 d(rng) * 1e-4, d(rng) * 1e-4, d(rng) * 1e-4, d(rng) * 1e-3, d(rng) * 1e-3, d(rng) * 1e-3);
  }
  std::fclose(a);
  std::fclose(g);
  std::fclose(e);
}

void run_reader(benchmark::State& state, const ReadOptions& opt) {
  std::uintmax_t bytes = std::filesystem::file_size(opt.acc_path);
  if (!opt.gyr_path.empty()) bytes += std::filesystem::file_size(opt.gyr_path);
  for (auto _ : state) {
    double sum = 0;
    const imurt::Status read = for_each_sample(opt, [&](const TimedSample& s) {
      sum += s.acc(0);
      return true;
    });
    if (!read) {
      state.SkipWithError(read.error().message.c_str());
      break;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * static_cast<std::int64_t>(state.iterations()));
}

void BM_Reader_ImuTk(benchmark::State& state) {
  ReadOptions o;
  o.format = InputFormat::kImuTk;
  o.acc_path = bench_file("acc.txt");
  o.gyr_path = bench_file("gyr.txt");
  run_reader(state, o);
}
BENCHMARK(BM_Reader_ImuTk)->Unit(benchmark::kMillisecond);

void BM_Reader_Euroc(benchmark::State& state) {
  ReadOptions o;
  o.format = InputFormat::kEuroc;
  o.acc_path = bench_file("imu.csv");
  run_reader(state, o);
}
BENCHMARK(BM_Reader_Euroc)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  write_text_files(200'000);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const char* n : {"acc.txt", "gyr.txt", "imu.csv"}) std::remove(bench_file(n).c_str());
  return 0;
}
