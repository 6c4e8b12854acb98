// bench_ring: imurt::ring::SpscRing against boost::lockfree::spsc_queue and moodycamel::ReaderWriterQueue, side by side
// in one run, 64-byte imurt::ImuSample elements, producer and consumer pinned to two different CPUs.
//  - throughput: one producer pushes --items samples (spinning while full), one consumer pops them; items/s.
//  - round trip: ping-pong through two queues (main -> echo -> main), one sample in flight; p50/p99/p99.9 in ns.
// Every figure is the median over --reps repetitions (queues interleaved within each repetition).
// Extra row: imurt::ring::SpscRing + imurt::ring::Doorbell with a SLEEPING echo thread (futex wake-up per message): the
// RT loop's idle case. Usage: bench_ring [--reps N] [--items N] [--trips N] [--capacity N] [--cpus A,B] [--fifo PRIO]
// --fifo runs the two measuring threads SCHED_FIFO (needs CAP_SYS_NICE / ulimit -r): on a loaded machine, normal
// scheduling time-slices the spinning threads against other work and the figures measure the scheduler instead.
#include <pthread.h>
#include <sched.h>

#include <readerwriterqueue/readerwriterqueue.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "imurt/core/types.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/ring/spsc_ring.hpp"
#include "imurt/rt/rt_loop.hpp"

namespace {

using imurt::ImuSample;
constexpr std::size_t kBoostCapacity = 1024;  // boost's compile-time capacity variant (its fastest form)

struct Options {
  int reps = 7;
  std::uint64_t items = 5'000'000;
  std::uint64_t trips = 200'000;
  std::size_t capacity = 1024;
  int cpu_a = 0, cpu_b = 1;
};

// ---- adapters: push(const T&) -> bool, pop(T&) -> bool, never allocating ----
struct ImurtQueue {
  explicit ImurtQueue(std::size_t cap) : q(cap) {}
  bool push(const ImuSample& s) noexcept { return q.try_push(s); }
  bool pop(ImuSample& s) noexcept { return q.try_pop(s); }
  imurt::ring::SpscRing<ImuSample> q;
};
struct BoostQueue {
  explicit BoostQueue(std::size_t) {}
  bool push(const ImuSample& s) noexcept { return q.push(s); }
  bool pop(ImuSample& s) noexcept { return q.pop(s); }
  boost::lockfree::spsc_queue<ImuSample, boost::lockfree::capacity<kBoostCapacity>> q;
};
struct MoodyQueue {
  explicit MoodyQueue(std::size_t cap) : q(cap) {}
  bool push(const ImuSample& s) noexcept { return q.try_enqueue(s); }  // try_: never allocates
  bool pop(ImuSample& s) noexcept { return q.try_dequeue(s); }
  moodycamel::ReaderWriterQueue<ImuSample> q;
};

int g_fifo_priority = 0;
std::atomic<bool> g_fifo_refused{false};

void pin(int cpu) {
  if (g_fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = g_fifo_priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) g_fifo_refused.store(true);
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  if (pthread_setaffinity_np(pthread_self(), sizeof(set), &set) != 0) {
    std::fprintf(stderr, "bench_ring: warning: cannot pin to CPU %d\n", cpu);
  }
}

inline std::int64_t now_ns() noexcept {
  return imurt::monotonic_now();
}

// The calling thread (already pinned to cpu_a) produces; one thread pinned to cpu_b consumes. No third thread: under
// SCHED_FIFO an unpinned orchestrator could be starved by the two spinning threads.
template <class Q>
double throughput_once(const Options& o) {
  auto q = std::make_unique<Q>(o.capacity);
  std::atomic<bool> ready{false};
  std::atomic<std::int64_t> t_end{0};
  std::uint64_t checksum = 0;
  std::thread consumer([&] {
    pin(o.cpu_b);
    ready.store(true, std::memory_order_release);
    ImuSample s;
    for (std::uint64_t i = 0; i < o.items;) {
      if (q->pop(s)) {
        checksum += s.sequence;
        ++i;
      }
    }
    t_end.store(now_ns());
  });
  while (!ready.load(std::memory_order_acquire)) std::this_thread::yield();
  const std::int64_t t0 = now_ns();
  ImuSample s;
  for (std::uint64_t i = 0; i < o.items; ++i) {
    s.sequence = static_cast<std::uint32_t>(i);
    while (!q->push(s)) {
    }
  }
  consumer.join();
  const std::int64_t t1 = t_end.load();
  std::uint64_t expect = 0;
  for (std::uint64_t i = 0; i < o.items; ++i) expect += static_cast<std::uint32_t>(i);
  if (checksum != expect) {
    std::fprintf(stderr, "bench_ring: checksum mismatch (lost or duplicated items)\n");
    std::exit(1);
  }
  return static_cast<double>(o.items) / (static_cast<double>(t1 - t0) * 1e-9);
}

struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0;
};

Percentiles percentiles(std::vector<std::int64_t>& v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const auto idx = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    return static_cast<double>(v[idx]);
  };
  return {at(0.50), at(0.99), at(0.999)};
}

// Ping-pong: main thread (cpu_a) sends, echo thread (cpu_b) returns; one message in flight.
template <class Q>
Percentiles round_trip_once(const Options& o) {
  auto ping = std::make_unique<Q>(o.capacity);
  auto pong = std::make_unique<Q>(o.capacity);
  std::vector<std::int64_t> rtt(o.trips);
  std::atomic<bool> ready{false};
  std::thread echo([&] {
    pin(o.cpu_b);
    ready.store(true);
    ImuSample s;
    for (std::uint64_t i = 0; i < o.trips; ++i) {
      while (!ping->pop(s)) {
      }
      while (!pong->push(s)) {
      }
    }
  });
  while (!ready.load()) std::this_thread::yield();
  ImuSample s;
  for (std::uint64_t i = 0; i < o.trips; ++i) {
    s.sequence = static_cast<std::uint32_t>(i);
    const std::int64_t t0 = now_ns();
    while (!ping->push(s)) {
    }
    while (!pong->pop(s)) {
    }
    rtt[i] = now_ns() - t0;
  }
  echo.join();
  return percentiles(rtt);
}

// Ping-pong where the echo thread sleeps on a Doorbell between messages (futex wake per message).
Percentiles round_trip_doorbell_once(const Options& o) {
  imurt::ring::SpscRing<ImuSample> ping(o.capacity), pong(o.capacity);
  imurt::ring::Doorbell bell;
  const std::uint64_t trips = std::max<std::uint64_t>(o.trips / 10, 1000);  // each trip sleeps: fewer of them
  std::vector<std::int64_t> rtt(trips);
  std::atomic<bool> ready{false};
  std::thread echo([&] {
    pin(o.cpu_b);
    ready.store(true);
    ImuSample s;
    for (std::uint64_t i = 0; i < trips;) {
      const auto seen = bell.epoch();
      if (ping.try_pop(s)) {
        while (!pong.try_push(s)) {
        }
        ++i;
        continue;
      }
      bell.wait_for(seen, std::chrono::milliseconds(100));
    }
  });
  while (!ready.load()) std::this_thread::yield();
  ImuSample s;
  for (std::uint64_t i = 0; i < trips; ++i) {
    // Give the echo thread time to fall asleep so that every trip measures a futex wake-up.
    const std::int64_t idle_until = now_ns() + 20'000;
    while (now_ns() < idle_until) {
    }
    s.sequence = static_cast<std::uint32_t>(i);
    const std::int64_t t0 = now_ns();
    while (!ping.try_push(s)) {
    }
    bell.ring();
    while (!pong.try_pop(s)) {
    }
    rtt[i] = now_ns() - t0;
  }
  echo.join();
  return percentiles(rtt);
}

// RtLoop<FloatCorrector>: main thread (cpu_a) pushes raw samples, the RT thread (cpu_b) corrects them into one
// consumer ring big enough to hold them all (no consumer thread competes for the two CPUs). Returns samples/s.
double rt_loop_once(const Options& o, imurt::rt::RtLoopStats& stats) {
  imurt::corrector::ImuCalibration cal;
  cal.acc.T(0, 1) = 0.01;
  cal.acc.K = Eigen::Vector3d(1.01, 0.99, 1.002);
  cal.acc.b = Eigen::Vector3d(0.05, -0.1, 0.2);
  cal.gyr.K = Eigen::Vector3d(0.99, 1.02, 1.0);
  cal.gyr.b = Eigen::Vector3d(0.001, -0.002, 0.003);
  const std::uint64_t n = std::min<std::uint64_t>(o.items, 1'000'000);
  imurt::ring::SpscRing<ImuSample> raw(4096), out(n);
  imurt::ring::Doorbell bell;
  imurt::rt::RtLoopConfig cfg;
  cfg.priority = g_fifo_priority;
  cfg.cpu = o.cpu_b;
  cfg.realtime.lock_memory = false;
  imurt::rt::RtLoop<imurt::corrector::FloatCorrector> loop(raw, bell, imurt::corrector::FloatCorrector(cal), cfg);
  loop.add_consumer(out);
  (void)loop.start();
  const std::int64_t t0 = now_ns();
  ImuSample s;
  for (std::uint64_t i = 0; i < n; ++i) {
    s.sequence = static_cast<std::uint32_t>(i);
    while (!raw.try_push(s)) {
    }
    bell.ring();
  }
  while (loop.stats().processed < n) std::this_thread::yield();
  const std::int64_t t1 = now_ns();
  loop.stop();
  stats = loop.stats();
  return static_cast<double>(n) / (static_cast<double>(t1 - t0) * 1e-9);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Row {
  const char* name;
  std::vector<double> tput, p50, p99, p999;
};

template <class Q>
void run_one(Row& row, const Options& o) {
  row.tput.push_back(throughput_once<Q>(o));
  const Percentiles p = round_trip_once<Q>(o);
  row.p50.push_back(p.p50);
  row.p99.push_back(p.p99);
  row.p999.push_back(p.p999);
}

std::uint64_t parse_u64(const char* flag, const char* v) {
  char* end = nullptr;
  const unsigned long long x = std::strtoull(v, &end, 10);
  if (end == v || *end != '\0' || x == 0) {
    std::fprintf(stderr, "bench_ring: error: %s expects a positive integer, got '%s'\n", flag, v);
    std::exit(1);
  }
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; i += 2) {  // every option takes one value
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (v == nullptr) {
      std::fprintf(stderr, "bench_ring: error: %s needs a value\n", a.c_str());
      return 1;
    }
    if (a == "--reps") {
      o.reps = static_cast<int>(parse_u64("--reps", v));
    } else if (a == "--items") {
      o.items = parse_u64("--items", v);
    } else if (a == "--trips") {
      o.trips = parse_u64("--trips", v);
    } else if (a == "--capacity") {
      o.capacity = parse_u64("--capacity", v);
    } else if (a == "--fifo") {
      g_fifo_priority = static_cast<int>(std::min<std::uint64_t>(parse_u64("--fifo", v), 99));
    } else if (a == "--cpus") {
      if (std::sscanf(v, "%d,%d", &o.cpu_a, &o.cpu_b) != 2) {
        std::fprintf(stderr, "bench_ring: error: --cpus expects A,B, got '%s'\n", v);
        return 1;
      }
    } else {
      std::fprintf(stderr, "bench_ring: error: unknown option %s\n", a.c_str());
      return 1;
    }
  }
  if (o.capacity != kBoostCapacity) {
    std::fprintf(stderr, "bench_ring: note: boost::lockfree::spsc_queue uses its compile-time capacity %zu\n",
                 kBoostCapacity);
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  pin(o.cpu_a);  // the main thread is the producer / pinger throughout
  std::printf("bench_ring: %zu-byte samples, capacity %zu, %d reps, %llu items, %llu round trips, CPUs %d,%d, %s\n",
              sizeof(ImuSample), o.capacity, o.reps, static_cast<unsigned long long>(o.items),
              static_cast<unsigned long long>(o.trips), o.cpu_a, o.cpu_b,
              g_fifo_priority > 0 ? ("SCHED_FIFO " + std::to_string(g_fifo_priority)).c_str() : "normal scheduling");

  Row imurt_row{"imurt::ring::SpscRing", {}, {}, {}, {}};
  Row boost_row{"boost::lockfree::spsc_queue", {}, {}, {}, {}};
  Row moody_row{"moodycamel::ReaderWriterQueue", {}, {}, {}, {}};
  Row bell_row{"imurt::ring::SpscRing + imurt::ring::Doorbell (sleeping echo)", {}, {}, {}, {}};
  for (int r = 0; r < o.reps; ++r) {
    // Rotate the order each repetition so that no queue always runs first (cache / frequency effects).
    for (int k = 0; k < 3; ++k) {
      switch ((r + k) % 3) {
        case 0:
          run_one<ImurtQueue>(imurt_row, o);
          break;
        case 1:
          run_one<BoostQueue>(boost_row, o);
          break;
        default:
          run_one<MoodyQueue>(moody_row, o);
          break;
      }
    }
    const Percentiles p = round_trip_doorbell_once(o);
    bell_row.p50.push_back(p.p50);
    bell_row.p99.push_back(p.p99);
    bell_row.p999.push_back(p.p999);
  }

  std::printf("\n%-44s %14s %14s %10s %10s %10s\n", "queue (median of reps)", "Mitems/s", "[min..max]", "RTT p50",
              "RTT p99", "RTT p99.9");
  for (const Row* row : {&imurt_row, &boost_row, &moody_row, &bell_row}) {
    char range[64] = "-";
    char tput[32] = "-";
    if (!row->tput.empty()) {
      const auto [mn, mx] = std::minmax_element(row->tput.begin(), row->tput.end());
      std::snprintf(tput, sizeof tput, "%.1f", median(row->tput) * 1e-6);
      std::snprintf(range, sizeof range, "[%.1f..%.1f]", *mn * 1e-6, *mx * 1e-6);
    }
    std::printf("%-44s %14s %14s %8.0fns %8.0fns %8.0fns\n", row->name, tput, range, median(row->p50), median(row->p99),
                median(row->p999));
  }
  std::vector<double> rt_rate, rt_p50, rt_p99, rt_max;
  for (int r = 0; r < o.reps; ++r) {
    imurt::rt::RtLoopStats st;
    rt_rate.push_back(rt_loop_once(o, st));
    rt_p50.push_back(static_cast<double>(st.service_quantile_ns(0.5)));
    rt_p99.push_back(static_cast<double>(st.service_quantile_ns(0.99)));
    rt_max.push_back(static_cast<double>(st.max_service_ns));
  }
  std::printf(
      "\nRtLoop<FloatCorrector> (raw ring -> a = T K (raw - b) -> consumer ring, producer ringing the "
      "Doorbell per "
      "sample):\n  %.1f M samples/s; service time per sample (pop to last push, log2-bucket upper bounds) p50 <= "
      "%.0f ns, p99 <= %.0f ns, max %.0f ns (medians of reps)\n",
      median(rt_rate) * 1e-6, median(rt_p50), median(rt_p99), median(rt_max));
  if (g_fifo_refused.load()) std::printf("warning: SCHED_FIFO was refused; figures are under normal scheduling\n");
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) > 0) std::printf("load average at the end: %.2f\n", load[0]);
  const double ours = median(imurt_row.tput);
  const double best_peer = std::max(median(boost_row.tput), median(moody_row.tput));
  std::printf("\nthroughput imurt / faster peer: %.2f; RTT p50 imurt / best peer: %.2f\n", ours / best_peer,
              median(imurt_row.p50) / std::min(median(boost_row.p50), median(moody_row.p50)));
  return 0;
}
