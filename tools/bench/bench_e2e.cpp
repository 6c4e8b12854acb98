// End to end: a simulated IG1 on a pseudo-terminal -> termios transport -> LPBUS parser -> raw ring -> real-time
// corrector -> output ring -> consumer. Prints latency percentiles (simulator's write() of a frame to the consumer's
// pop of the corrected sample) and the CPU use of the driver side (driver + real-time threads) at the stream rate,
// beside the wire time of one frame at 921600 baud.
//
//   bench_e2e [--rate HZ] [--seconds S] [--precision 16|32] [--fifo PRIO]
//
// The simulator runs on its own thread in this process (imurt::sim::Device + Generator, paced with absolute
// deadlines), so both ends read the same CLOCK_MONOTONIC. CPU of the driver side = process CPU time minus the
// simulator thread's and the consumer thread's own CPU time.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "imurt/io/transport.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/sim/device.hpp"
#include "imurt/sim/generator.hpp"
#include "imurt/sim/runner.hpp"
#include "imurt/types.hpp"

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
  SimThread(const imurt::sim::SimConfig& cfg, int master_fd, std::size_t max_frames)
      : cfg_(cfg), fd_(master_fd) {
    sent_.reserve(max_frames);
  }
  void start() { th_ = std::thread([this] { run(); }); }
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

}  // namespace

int main(int argc, char** argv) {
  double rate = 400, seconds = 20;
  int precision = 32, fifo = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rate") rate = std::atof(argv[i + 1]);
    else if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (a == "--precision") precision = std::atoi(argv[i + 1]);
    else if (a == "--fifo") fifo = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: bench_e2e [--rate HZ] [--seconds S] [--precision 16|32] [--fifo PRIO]\n");
      return 2;
    }
  }

  imurt::sim::SimConfig cfg = imurt::sim::default_config();
  cfg.rate_hz = rate;
  cfg.duration_s = 0;  // endless; we stop it
  cfg.profile.type = imurt::sim::ProfileType::kStatic;

  imurt::sim::Pty pty;
  std::string err;
  if (!pty.open(err)) {
    std::fprintf(stderr, "bench_e2e: %s\n", err.c_str());
    return 1;
  }
  ::fcntl(pty.fd(), F_SETFL, ::fcntl(pty.fd(), F_GETFL) | O_NONBLOCK);

  const auto max_frames = static_cast<std::size_t>(rate * (seconds + 10));
  SimThread sim(cfg, pty.fd(), max_frames);
  sim.start();

  imurt::pipeline::PipelineConfig pcfg;
  pcfg.session.stream_rate_hz = static_cast<std::uint32_t>(rate);
  pcfg.session.format.precision32 = precision == 32;
  pcfg.session.reconnect = false;
  pcfg.rt.priority = fifo;
  auto transport = imurt::io::make_serial_transport(pty.slave_path(), 921600);
  imurt::pipeline::Pipeline pipe(*transport, pcfg);
  const Nanoseconds warmup_ns = 2'000'000'000;
  const Nanoseconds t_start = imurt::monotonic_now();
  const auto res = pipe.start(t_start + warmup_ns + static_cast<Nanoseconds>(seconds * 1e9));
  if (!res.ok) {
    std::fprintf(stderr, "bench_e2e: connect failed: %s\n", res.error.c_str());
    sim.stop();
    return 1;
  }
  if (!pipe.realtime_warning().empty()) std::fprintf(stderr, "bench_e2e: %s\n", pipe.realtime_warning().c_str());

  struct Got {
    std::uint32_t ticks;
    Nanoseconds pop_ns;
  };
  std::vector<Got> got;
  got.reserve(max_frames);
  Nanoseconds proc_cpu0 = 0, cons_mark = 0, wall0 = 0;
  bool measuring = false;
  imurt::ImuSample s;
  for (;;) {
    const std::uint32_t seen = pipe.output_bell().epoch();
    const bool done = pipe.finished();
    while (pipe.output().try_pop(s)) {
      const Nanoseconds now = imurt::monotonic_now();
      if (!measuring && now - t_start >= warmup_ns) {
        measuring = true;
        proc_cpu0 = process_cpu_ns();
        cons_mark = thread_cpu_ns();
        wall0 = now;
      }
      if (measuring && got.size() < got.capacity()) got.push_back({s.sensor_ticks, now});
    }
    if (done) break;
    pipe.output_bell().wait_for(seen, std::chrono::milliseconds(50));
  }
  const Nanoseconds wall1 = imurt::monotonic_now();
  const Nanoseconds proc_cpu1 = process_cpu_ns();
  const Nanoseconds cons_cpu1 = thread_cpu_ns();
  const auto stats = pipe.stats();
  pipe.stop();
  // The simulator thread's CPU during the measured window is estimated pro rata (it runs at a constant rate).
  sim.stop();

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
  const double wall_s = static_cast<double>(wall1 - wall0) / 1e9;
  const double sim_total_s = static_cast<double>(wall1 - t_start) / 1e9;
  const double sim_cpu_window = static_cast<double>(sim.cpu_ns()) * (wall_s / std::max(sim_total_s, 1e-9));
  const double driver_cpu =
      static_cast<double>(proc_cpu1 - proc_cpu0) - sim_cpu_window - static_cast<double>(cons_cpu1 - cons_mark);

  imurt::lpbus::DataFormat fmt = pcfg.session.format;
  const std::size_t frame_bytes =
      imurt::lpbus::kHeaderSize + imurt::lpbus::data_payload_size(fmt) + imurt::lpbus::kTrailerSize;
  const double wire_us = static_cast<double>(frame_bytes) * 10.0 / 921600.0 * 1e6;

  std::printf("bench_e2e: sim on a pty -> driver -> ring -> RT corrector -> consumer, %.0f Hz, %d-bit, %.1f s measured\n",
              rate, precision, wall_s);
  std::printf("  samples matched        %zu (sent %zu, received %zu; raw drops %llu, output drops %llu, bad frames %llu)\n",
              lat_us.size(), sent.size(), got.size(), static_cast<unsigned long long>(stats.raw_dropped),
              static_cast<unsigned long long>(stats.output_dropped),
              static_cast<unsigned long long>(stats.session.parser.bad_checksum + stats.session.parser.bad_terminator));
  std::printf("  frame                  %zu bytes = %.1f us on the wire at 921600 baud (8N1)\n", frame_bytes, wire_us);
  std::printf("  latency write->pop     p50 %.1f us   p99 %.1f us   p99.9 %.1f us   max %.1f us\n",
              percentile(lat_us, 50), percentile(lat_us, 99), percentile(lat_us, 99.9), percentile(lat_us, 100));
  std::printf("  driver+RT CPU          %.3f %% of one core (%.2f us per sample)\n", 100.0 * driver_cpu / (wall_s * 1e9),
              driver_cpu / 1e3 / std::max<double>(1, static_cast<double>(got.size())));
  if (!pipe.realtime_warning().empty()) std::printf("  scheduling             %s\n", pipe.realtime_warning().c_str());
  return lat_us.empty() ? 1 : 0;
}
