// End to end: a simulated IG1 on a pseudo-terminal -> termios transport -> LPBUS parser -> raw ring -> real-time
// corrector -> output ring -> consumer. Prints latency percentiles (simulator's write() of a frame to the consumer's
// pop of the corrected sample) and the CPU use of the driver side (driver + real-time threads) at the stream rate,
// beside the wire time of one frame at 921600 baud.
//
//   bench_e2e [--rate HZ] [--seconds S] [--precision 16|32] [--fifo PRIO] [--reps N] [--cpu N] [--threads 1|2|both]
//             [--consumer-poll-ms MS] [--read-period-ms MS]
//
// The simulator runs on its own thread in this process (imurt::sim::Device + Generator, paced with absolute
// deadlines), so both ends read the same CLOCK_MONOTONIC. CPU of the driver side = the driver thread's and the RT
// thread's own CPU clocks (pthread_getcpuclockid) over the measured window; the process's total is printed beside
// it. With --reps N the run is repeated N times and the medians are printed last. --cpu N pins the driver thread,
// the RT thread and the consumer to CPU N and the simulator (the "device") to another CPU. --threads 2 runs the
// corrector on its own RT thread (the default pipeline), 1 on the driver thread (CorrectorThread::kDriver); both
// (the default) alternates the two, run by run, so that they see the same machine, and prints the medians of each.
// --consumer-poll-ms MS: the consumer drains the output ring every MS ms instead of sleeping on its
// imurt::ring::Doorbell, so the pipeline never has to wake it (latency then includes up to MS ms of waiting in the
// ring). --read-period-ms MS: the driver reads periodically (SessionConfig::read_period_ns) instead of waking for every
// frame.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/resource.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/rt/realtime.hpp"
#include "imurt/sim/device.hpp"
#include "imurt/sim/generator.hpp"
#include "imurt/sim/runner.hpp"
#include "imurt/transport/transport.hpp"

namespace {

using imurt::Nanoseconds;

Nanoseconds thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}
Nanoseconds process_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

struct Sent {
  std::uint32_t ticks;
  Nanoseconds write_ns;  // just before write() of the frame
};

// Device side: answers the handshake and streams at the configured rate until stop.
class SimThread {
 public:
  SimThread(const imurt::sim::SimConfig& cfg, int master_fd, std::size_t max_frames, int cpu)
      : cfg_(cfg), fd_(master_fd), cpu_(cpu) {
    sent_.reserve(max_frames);
  }
  void start() {
    th_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_.store(true);
    if (th_.joinable()) th_.join();
  }
  const std::vector<Sent>& sent() const { return sent_; }
  Nanoseconds cpu_ns() const { return cpu_ns_; }
  std::uint64_t write_errors() const { return write_errors_; }

 private:
  void write_all(const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN) {
          pollfd pfd{fd_, POLLOUT, 0};
          ::poll(&pfd, 1, 10);
          continue;
        }
        ++write_errors_;
        return;
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
  }
  void run() {
    if (cpu_ >= 0) (void)imurt::rt::pin_current_thread(cpu_);
    imurt::sim::Device dev(cfg_);
    imurt::sim::Generator gen(cfg_, true);
    std::vector<std::uint8_t> replies;
    std::vector<std::uint8_t> frame(imurt::lpbus::kMaxEncodedFrame);
    std::uint8_t in[512];
    imurt::sim::TrueSample t;
    imurt::sim::RawSample r;
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    double rate = dev.stream_hz();
    while (!stop_.load(std::memory_order_relaxed)) {
      // Host bytes (handshake) first.
      for (;;) {
        const ssize_t n = ::read(fd_, in, sizeof in);
        if (n <= 0) break;
        replies.clear();
        dev.receive({in, static_cast<std::size_t>(n)}, replies);
        if (!replies.empty()) write_all(replies.data(), replies.size());
      }
      if (dev.stream_hz() != rate) {
        rate = dev.stream_hz();
        gen.set_rate(rate);
      }
      if (!gen.next(t, r)) break;
      imurt::sim::WireTruth wt;
      const std::size_t n = dev.on_sample(t, r, frame, &wt);
      if (n > 0) {
        const Nanoseconds now = imurt::monotonic_now();
        if (sent_.size() < sent_.capacity()) sent_.push_back({wt.ticks, now});
        write_all(frame.data(), n);
      }
      const auto step = static_cast<long>(1e9 / rate);
      next.tv_nsec += step;
      while (next.tv_nsec >= 1'000'000'000L) {
        next.tv_nsec -= 1'000'000'000L;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    cpu_ns_ = thread_cpu_ns();
  }

  imurt::sim::SimConfig cfg_;
  int fd_;
  int cpu_;
  std::vector<Sent> sent_;
  std::atomic<bool> stop_{false};
  std::thread th_;
  Nanoseconds cpu_ns_ = 0;
  std::uint64_t write_errors_ = 0;
};

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

struct RunResult {
  bool ok = false;
  double wall_s = 0;
  std::size_t matched = 0, sent = 0, received = 0;
  unsigned long long raw_drops = 0, out_drops = 0, bad_frames = 0;
  double p50 = 0, p99 = 0, p999 = 0, pmax = 0;
  double driver_pct = 0, rt_pct = 0, process_pct = 0, us_per_sample = 0;
  std::uint64_t rt_wakeups = 0;
  std::size_t frame_bytes = 0;
  std::string warning;
};

// The simulated device: static, endless (the bench stops it), at `rate`.
imurt::sim::SimConfig static_config(double rate) {
  imurt::sim::SimConfig cfg = imurt::sim::default_config();
  cfg.rate_hz = rate;
  cfg.duration_s = 0;
  cfg.profile.type = imurt::sim::ProfileType::kStatic;
  return cfg;
}

// A pty whose master (the device side) does not block the simulator thread.
bool open_device_pty(imurt::sim::Pty& pty) {
  if (const imurt::Status s = pty.open(); !s) {
    std::fprintf(stderr, "bench_e2e: %s\n", s.error().message.c_str());
    return false;
  }
  ::fcntl(pty.fd(), F_SETFL, ::fcntl(pty.fd(), F_GETFL) | O_NONBLOCK);
  return true;
}

RunResult run_once(double rate, double seconds, int precision, int fifo, int cpu, int threads, int consumer_poll_ms,
                   double read_period_ms) {
  RunResult out;
  const imurt::sim::SimConfig cfg = static_config(rate);
  imurt::sim::Pty pty;
  if (!open_device_pty(pty)) return out;

  const auto max_frames = static_cast<std::size_t>(rate * (seconds + 10));
  SimThread sim(cfg, pty.fd(), max_frames, cpu >= 0 ? (cpu == 0 ? 1 : 0) : -1);
  sim.start();

  imurt::pipeline::ImuPipelineConfig pcfg;
  pcfg.session.stream_rate_hz = static_cast<std::uint32_t>(rate);
  pcfg.session.format.precision32 = precision == 32;
  pcfg.session.reconnect = false;
  pcfg.session.read_period_ns = static_cast<Nanoseconds>(read_period_ms * 1e6);
  pcfg.rt.priority = fifo;
  pcfg.rt.cpu = cpu;
  pcfg.driver_cpu = cpu;
  pcfg.corrector_thread =
      threads == 1 ? imurt::pipeline::CorrectorThread::kDriver : imurt::pipeline::CorrectorThread::kRt;
  if (cpu >= 0) (void)imurt::rt::pin_current_thread(cpu);  // the consumer too
  auto transport = imurt::transport::make_serial_transport(pty.slave_path(), 921600);
  imurt::pipeline::ImuPipeline pipe(*transport, pcfg);
  const Nanoseconds warmup_ns = 2'000'000'000;
  const Nanoseconds t_start = imurt::monotonic_now();
  const auto res = pipe.start(t_start + warmup_ns + static_cast<Nanoseconds>(seconds * 1e9));
  if (!res) {
    std::fprintf(stderr, "bench_e2e: connect failed: %s\n", res.error().message.c_str());
    sim.stop();
    return out;
  }
  out.warning = pipe.realtime_warning();

  struct Got {
    std::uint32_t ticks;
    Nanoseconds pop_ns;
  };
  std::vector<Got> got;
  got.reserve(max_frames);
  Nanoseconds proc_cpu0 = 0, wall0 = 0;
  imurt::pipeline::ThreadCpu cpu0, cpu1;
  std::uint64_t wake0 = 0;
  bool measuring = false, closed = false;
  Nanoseconds wall1 = 0, proc_cpu1 = 0;
  const Nanoseconds end_ns = t_start + warmup_ns + static_cast<Nanoseconds>(seconds * 1e9);
  imurt::ImuSample s;
  for (;;) {
    const std::uint32_t seen = pipe.output_bell().epoch();
    while (pipe.output().try_pop(s)) {
      const Nanoseconds now = imurt::monotonic_now();
      if (!measuring && now - t_start >= warmup_ns) {
        measuring = true;
        proc_cpu0 = process_cpu_ns();
        cpu0 = pipe.thread_cpu();
        wake0 = pipe.stats().rt.wakeups;
        wall0 = now;
      }
      if (measuring && got.size() < got.capacity()) got.push_back({s.sensor_ticks, now});
    }
    // Close the CPU window while both threads still run (their clocks are gone once joined).
    if (measuring && !closed && imurt::monotonic_now() >= end_ns - 200'000'000) {
      closed = true;
      wall1 = imurt::monotonic_now();
      proc_cpu1 = process_cpu_ns();
      cpu1 = pipe.thread_cpu();
      out.rt_wakeups = pipe.stats().rt.wakeups - wake0;
    }
    if (pipe.finished()) break;
    if (consumer_poll_ms > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(consumer_poll_ms));  // drains in batches, never rung
    } else {
      pipe.output_bell().wait_for(seen, std::chrono::milliseconds(50));
    }
  }
  const auto stats = pipe.stats();
  pipe.stop();
  sim.stop();
  if (!closed) {
    std::fprintf(stderr, "bench_e2e: the stream ended before the measured window closed\n");
    return out;
  }

  // Match received samples to sent frames by sensor ticks (both in order).
  const auto& sent = sim.sent();
  std::vector<double> lat_us;
  lat_us.reserve(got.size());
  std::size_t j = 0;
  for (const auto& g : got) {
    while (j < sent.size() && sent[j].ticks != g.ticks) ++j;
    if (j == sent.size()) break;
    lat_us.push_back(static_cast<double>(g.pop_ns - sent[j].write_ns) / 1e3);
  }
  out.wall_s = static_cast<double>(wall1 - wall0) / 1e9;
  const double window_ns = static_cast<double>(wall1 - wall0);
  const double drv = static_cast<double>(cpu1.driver_ns - cpu0.driver_ns);
  const double rt = static_cast<double>(cpu1.rt_ns - cpu0.rt_ns);
  out.driver_pct = 100.0 * drv / window_ns;
  out.rt_pct = 100.0 * rt / window_ns;
  out.process_pct = 100.0 * static_cast<double>(proc_cpu1 - proc_cpu0) / window_ns;
  const double samples_in_window = out.wall_s * rate;
  out.us_per_sample = (drv + rt) / 1e3 / std::max(1.0, samples_in_window);

  out.matched = lat_us.size();
  out.sent = sent.size();
  out.received = got.size();
  out.raw_drops = stats.session.ring_overflows;
  out.out_drops = stats.output_dropped;
  out.bad_frames = stats.session.parser.bad_checksum + stats.session.parser.bad_terminator;
  out.p50 = percentile(lat_us, 50);
  out.p99 = percentile(lat_us, 99);
  out.p999 = percentile(lat_us, 99.9);
  out.pmax = percentile(lat_us, 100);
  imurt::lpbus::DataFormat fmt = pcfg.session.format;
  out.frame_bytes = imurt::lpbus::kHeaderSize + imurt::lpbus::data_payload_size(fmt) + imurt::lpbus::kTrailerSize;
  out.ok = !lat_us.empty();
  return out;
}

// The floor: what one wake-up per frame costs on this machine before any driver work. A thread that only reads each
// frame off the same pty (blocking read on a raw tty, VMIN 0 / VTIME 100 ms, as the driver's transport does) and
// throws it away, fed by the same simulator thread at the same rate. Its CPU per frame is the kernel's and the
// hypervisor's share (tty wake-up, context switches, interrupts); driver + corrector minus the floor is the driver's
// own cost.
RunResult run_floor(double rate, double seconds, int cpu) {
  RunResult out;
  const imurt::sim::SimConfig cfg = static_config(rate);
  imurt::sim::Pty pty;
  if (!open_device_pty(pty)) return out;
  const int fd = ::open(pty.slave_path().c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    std::fprintf(stderr, "bench_e2e: cannot open %s: %s\n", pty.slave_path().c_str(), std::strerror(errno));
    return out;
  }
  termios tio{};
  ::tcgetattr(fd, &tio);
  ::cfmakeraw(&tio);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 1;
  ::tcsetattr(fd, TCSANOW, &tio);
  const auto max_frames = static_cast<std::size_t>(rate * (seconds + 10));
  SimThread sim(cfg, pty.fd(), max_frames, cpu >= 0 ? (cpu == 0 ? 1 : 0) : -1);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> reads{0}, bytes{0};
  std::thread reader([&] {
    if (cpu >= 0) (void)imurt::rt::pin_current_thread(cpu);
    std::uint8_t buf[4096];
    while (!stop.load(std::memory_order_relaxed)) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n > 0) {
        reads.fetch_add(1, std::memory_order_relaxed);
        bytes.fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
      }
    }
  });
  sim.start();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const Nanoseconds wall0 = imurt::monotonic_now();
  const std::int64_t cpu0 = imurt::rt::thread_cpu_ns(reader.native_handle());
  const std::uint64_t reads0 = reads.load();
  std::this_thread::sleep_for(std::chrono::nanoseconds(static_cast<Nanoseconds>(seconds * 1e9)));
  const Nanoseconds wall1 = imurt::monotonic_now();
  const std::int64_t cpu1 = imurt::rt::thread_cpu_ns(reader.native_handle());
  const std::uint64_t reads1 = reads.load();
  stop.store(true);
  sim.stop();
  reader.join();
  ::close(fd);
  out.wall_s = static_cast<double>(wall1 - wall0) / 1e9;
  out.driver_pct = 100.0 * static_cast<double>(cpu1 - cpu0) / static_cast<double>(wall1 - wall0);
  out.us_per_sample = static_cast<double>(cpu1 - cpu0) / 1e3 / std::max(1.0, out.wall_s * rate);
  out.received = static_cast<std::size_t>(reads1 - reads0);
  out.sent = sim.sent().size();
  out.ok = bytes.load() > 0;
  return out;
}

double median_of(std::vector<RunResult>& runs, double RunResult::*field) {
  std::vector<double> v;
  v.reserve(runs.size());
  for (const auto& r : runs) v.push_back(r.*field);
  return percentile(v, 50);
}

}  // namespace

int main(int argc, char** argv) {
  double rate = 400, seconds = 20;
  int precision = 32, fifo = 0, reps = 1, cpu = -1, consumer_poll_ms = 0;
  double read_period_ms = 0;
  std::string threads = "both";
  const char* usage =
      "usage: bench_e2e [--rate HZ] [--seconds S>=1] [--precision 16|32] [--fifo PRIO] [--reps N] [--cpu N]"
      " [--threads 1|2|both] [--consumer-poll-ms MS] [--read-period-ms MS]\n";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rate")
      rate = std::atof(argv[i + 1]);
    else if (a == "--seconds")
      seconds = std::atof(argv[i + 1]);
    else if (a == "--precision")
      precision = std::atoi(argv[i + 1]);
    else if (a == "--fifo")
      fifo = std::atoi(argv[i + 1]);
    else if (a == "--reps")
      reps = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--cpu")
      cpu = std::atoi(argv[i + 1]);
    else if (a == "--read-period-ms")
      read_period_ms = std::max(0.0, std::atof(argv[i + 1]));
    else if (a == "--consumer-poll-ms")
      consumer_poll_ms = std::max(0, std::atoi(argv[i + 1]));
    else if (a == "--threads")
      threads = argv[i + 1];
    else {
      std::fprintf(stderr, "%s", usage);
      return 2;
    }
  }
  if (argc % 2 == 0 || seconds < 1 || (threads != "1" && threads != "2" && threads != "both")) {
    std::fprintf(stderr, "%s", usage);
    return 2;
  }
  std::vector<int> modes = {0};  // 0: the floor (a bare reader), 1 and 2: the pipeline with 1 or 2 threads
  if (threads != "2") modes.push_back(1);
  if (threads != "1") modes.push_back(2);
  std::vector<RunResult> runs[3];
  for (int k = 0; k < reps; ++k) {
    for (const int m : modes) {
      if (m == 0) {
        RunResult f = run_floor(rate, seconds, cpu);
        if (!f.ok) return 1;
        std::printf(
            "bench_e2e: floor, a bare reader of the same pty (one blocking read per frame, nothing else), %.0f Hz,"
            " %.1f s (run %d of %d)\n  CPU, %% of one core    reader thread %.3f %% (%.2f us per frame; %zu reads)\n",
            rate, f.wall_s, k + 1, reps, f.driver_pct, f.us_per_sample, f.received);
        std::fflush(stdout);
        runs[0].push_back(f);
        continue;
      }
      RunResult r = run_once(rate, seconds, precision, fifo, cpu, m, consumer_poll_ms, read_period_ms);
      if (!r.ok) return 1;
      const double wire_us = static_cast<double>(r.frame_bytes) * 10.0 / 921600.0 * 1e6;
      std::printf(
          "bench_e2e: sim on a pty -> driver -> %s -> consumer, %.0f Hz, %d-bit, %.1f s measured"
          " (run %d of %d)\n",
          m == 1 ? "corrector on the driver thread" : "ring -> RT corrector thread", rate, precision, r.wall_s, k + 1,
          reps);
      std::printf(
          "  samples matched        %zu (sent %zu, received %zu; raw drops %llu, output drops %llu, bad frames "
          "%llu)\n",
          r.matched, r.sent, r.received, r.raw_drops, r.out_drops, r.bad_frames);
      std::printf("  frame                  %zu bytes = %.1f us on the wire at 921600 baud (8N1)\n", r.frame_bytes,
                  wire_us);
      std::printf("  latency write->pop     p50 %.1f us   p99 %.1f us   p99.9 %.1f us   max %.1f us\n", r.p50, r.p99,
                  r.p999, r.pmax);
      std::printf(
          "  CPU, %% of one core    driver thread %.3f %%  RT thread %.3f %%  driver+RT %.3f %% (%.2f us per sample;"
          " RT wake-ups %llu)  whole process %.3f %%\n",
          r.driver_pct, r.rt_pct, r.driver_pct + r.rt_pct, r.us_per_sample,
          static_cast<unsigned long long>(r.rt_wakeups), r.process_pct);
      if (!r.warning.empty()) std::printf("  scheduling             %s\n", r.warning.c_str());
      std::fflush(stdout);
      runs[m].push_back(r);
    }
  }
  if (reps > 1) {
    std::vector<double> floor_pct;
    for (const auto& r : runs[0]) floor_pct.push_back(r.driver_pct);
    const double floor_median = percentile(floor_pct, 50);
    std::printf("median of %d runs, floor (bare reader): %.3f %% of one core (min %.3f %%; %.2f us per frame)\n", reps,
                floor_median, *std::min_element(floor_pct.begin(), floor_pct.end()),
                median_of(runs[0], &RunResult::us_per_sample));
    for (const int m : modes) {
      if (m == 0) continue;
      auto& v = runs[m];
      std::vector<double> total;
      total.reserve(v.size());
      for (const auto& r : v) total.push_back(r.driver_pct + r.rt_pct);
      const double min_total = *std::min_element(total.begin(), total.end());
      std::printf(
          "median of %d runs, %s: latency p50 %.1f us, p99 %.1f us, p99.9 %.1f us; driver %.3f %% + RT %.3f %%,"
          " driver+RT %.3f %% of one core (min %.3f %%; %.2f us per sample)\n",
          reps, m == 1 ? "1 thread (corrector on the driver thread)" : "2 threads (RT corrector thread)",
          median_of(v, &RunResult::p50), median_of(v, &RunResult::p99), median_of(v, &RunResult::p999),
          median_of(v, &RunResult::driver_pct), median_of(v, &RunResult::rt_pct), percentile(total, 50), min_total,
          median_of(v, &RunResult::us_per_sample));
      // Run by run: the pipeline minus the floor measured just before it (the machine's state changes slowly).
      if (read_period_ms > 0) continue;  // the floor wakes for every frame: no like-for-like difference
      std::vector<double> over;
      for (std::size_t i = 0; i < v.size() && i < runs[0].size(); ++i)
        over.push_back(v[i].driver_pct + v[i].rt_pct - runs[0][i].driver_pct);
      std::printf("    above the floor: median %.3f %% of one core (%.2f us per sample)\n", percentile(over, 50),
                  percentile(over, 50) / 100.0 / rate * 1e6);
    }
  }
  return 0;
}
