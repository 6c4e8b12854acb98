// Runs in the test VM (tests/support/vm.hpp): the driver pipeline on a real serial device through the chosen
// transport, for the host-side test to check against the simulator's truth.
//
//   vm_serial_stream --port P [--transport auto|serialport|termios] [--rate HZ] [--seconds S]
//                    [--latency-timer MS] [--watch NODE] [--stop-after-hangups N] --samples FILE --stats FILE
//     streams for S seconds (or until the session has seen N hang-ups: the simulator's end unplugs the adapter); FILE
//     gets every output sample (raw ImuSample records, this build's layout), the stats file "name value" lines: every
//     session counter, "note <open note>", and the guest-monotonic times at which NODE disappeared ("node_gone NS") and
//     came back ("node_back NS"), polled every 2 ms.
//   vm_serial_stream --rtt N --port P [--transport ...] [--latency-timer MS]
//     command round trips (GET_FIRMWARE_INFO -> its reply) in command mode: "rtt_us p50 p90 p99 max" and the note.
//   vm_serial_stream --open-only --port P [--transport ...] [--hold S]
//     opens the port, prints the open error (exit 1) or "opened" and "note <open note>" (exit 0), keeping it open
//     S seconds.
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "imurt/core/counters.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/transport/transport.hpp"

using namespace imurt;

namespace {

struct Args {
  std::string port, samples, stats, watch;
  transport::TransportKind kind = transport::TransportKind::kAuto;
  std::uint32_t rate = 100;
  double seconds = 3;
  double hold = 0;
  int latency_timer_ms = 1;
  std::uint64_t stop_after_hangups = 0;
  bool open_only = false;
  int rtt = 0;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "vm_serial_stream: %s\n", why.c_str());
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(k + " needs a value");
      return argv[++i];
    };
    if (k == "--port") {
      a.port = value();
    } else if (k == "--transport") {
      const std::string v = value();
      if (v == "auto")
        a.kind = transport::TransportKind::kAuto;
      else if (v == "serialport")
        a.kind = transport::TransportKind::kSerialPort;
      else if (v == "termios")
        a.kind = transport::TransportKind::kTermios;
      else
        usage("--transport " + v + ": expected auto, serialport or termios");
    } else if (k == "--rate") {
      a.rate = static_cast<std::uint32_t>(std::stoul(value()));
    } else if (k == "--seconds") {
      a.seconds = std::stod(value());
    } else if (k == "--hold") {
      a.hold = std::stod(value());
    } else if (k == "--latency-timer") {
      a.latency_timer_ms = std::stoi(value());
    } else if (k == "--stop-after-hangups") {
      a.stop_after_hangups = std::stoull(value());
    } else if (k == "--samples") {
      a.samples = value();
    } else if (k == "--stats") {
      a.stats = value();
    } else if (k == "--watch") {
      a.watch = value();
    } else if (k == "--rtt") {
      a.rtt = std::stoi(value());
    } else if (k == "--open-only") {
      a.open_only = true;
    } else {
      usage("unknown argument " + k);
    }
  }
  if (a.port.empty()) usage("--port is required");
  if (!a.open_only && a.rtt == 0 && (a.samples.empty() || a.stats.empty())) usage("--samples and --stats are required");
  return a;
}

int open_only(const Args& a) {
  auto t = transport::make_serial_transport(a.port, transport::SerialOptions{921600, a.latency_timer_ms}, a.kind);
  const Status s = t->open();
  if (!s) {
    std::printf("%s\n", s.error().message.c_str());
    return 1;
  }
  std::printf("opened\nnote %.*s\n", static_cast<int>(t->open_note().size()), t->open_note().data());
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::duration<double>(a.hold));
  return 0;
}

// Sends one LPBUS request and waits for the reply with the same command; the round trip in ns, or -1.
Nanoseconds round_trip(transport::Transport& t, lpbus::Parser& parser, lpbus::Command cmd, Nanoseconds timeout_ns) {
  std::array<std::uint8_t, lpbus::kMaxFrameSize> out{};
  const std::size_t n = lpbus::encode(1, static_cast<std::uint16_t>(cmd), {}, out);
  const Nanoseconds sent = monotonic_now();
  if (!t.write(std::span<const std::uint8_t>(out.data(), n), sent + timeout_ns).ok()) return -1;
  std::array<std::uint8_t, 4096> in{};
  Nanoseconds got = -1;
  while (got < 0 && monotonic_now() < sent + timeout_ns) {
    const transport::IoResult r = t.read(in, sent + timeout_ns);
    if (!r.ok()) continue;
    parser.feed(std::span<const std::uint8_t>(in.data(), r.bytes), r.host_time_ns, [&](const lpbus::Frame& f) {
      if (f.command == static_cast<std::uint16_t>(cmd)) got = f.host_time_ns;
    });
  }
  return got < 0 ? -1 : got - sent;
}

int rtt(const Args& a) {
  auto t = transport::make_serial_transport(a.port, transport::SerialOptions{921600, a.latency_timer_ms}, a.kind);
  if (const Status s = t->open(); !s) {
    std::printf("%s\n", s.error().message.c_str());
    return 1;
  }
  lpbus::Parser parser;
  (void)round_trip(*t, parser, lpbus::Command::kGotoCommandMode, 500'000'000);  // stops the stream
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::array<std::uint8_t, 4096> drain{};
  while (t->read(drain, monotonic_now() + 20'000'000).ok()) {
  }
  std::vector<Nanoseconds> v;
  for (int i = 0; i < a.rtt; ++i) {
    const Nanoseconds r = round_trip(*t, parser, lpbus::Command::kGetFirmwareInfo, 500'000'000);
    if (r < 0) {
      std::printf("no reply to request %d\n", i);
      return 1;
    }
    v.push_back(r);
  }
  std::sort(v.begin(), v.end());
  auto pct = [&](double q) {
    return static_cast<double>(v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]) * 1e-3;
  };
  std::printf("rtt_us %.0f %.0f %.0f %.0f\nnote %.*s\n", pct(0.5), pct(0.9), pct(0.99), pct(1.0),
              static_cast<int>(t->open_note().size()), t->open_note().data());
  return 0;
}

// Polls the device node; records when it goes and comes back (guest CLOCK_MONOTONIC, as the samples' host time).
class NodeWatch {
 public:
  explicit NodeWatch(std::string node) : node_(std::move(node)) {
    if (!node_.empty()) thread_ = std::thread([this] { run(); });
  }
  ~NodeWatch() { stop(); }
  NodeWatch(const NodeWatch&) = delete;
  NodeWatch& operator=(const NodeWatch&) = delete;
  void stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // "node_gone NS" / "node_back NS" lines; call after stop().
  [[nodiscard]] const std::vector<std::string>& events() const { return events_; }

 private:
  void run() {
    struct stat st {};
    bool present = ::stat(node_.c_str(), &st) == 0;
    while (!done_) {
      const bool now = ::stat(node_.c_str(), &st) == 0;
      if (now != present) {
        events_.push_back(std::string(now ? "node_back " : "node_gone ") + std::to_string(monotonic_now()));
        present = now;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  std::string node_;
  std::atomic<bool> done_{false};
  std::thread thread_;
  std::vector<std::string> events_;
};

int stream(const Args& a) {
  pipeline::ImuPipelineConfig cfg;
  cfg.session.stream_rate_hz = a.rate;
  cfg.rt.priority = 0;
  auto t = transport::make_serial_transport(a.port, transport::SerialOptions{921600, a.latency_timer_ms}, a.kind);
  NodeWatch watch(a.watch);
  pipeline::ImuPipeline p(*t, cfg);
  const Nanoseconds end = monotonic_now() + static_cast<Nanoseconds>(a.seconds * 1e9);
  if (const Status s = p.start(end); !s) {
    std::fprintf(stderr, "vm_serial_stream: %s\n", s.error().message.c_str());
    return 1;
  }
  const std::string note(t->open_note());
  std::vector<ImuSample> got;
  got.reserve(static_cast<std::size_t>(a.seconds * a.rate * 1.2) + 64);
  ImuSample s;
  while (!p.finished()) {
    const std::uint32_t seen = p.output_bell().epoch();
    while (p.output().try_pop(s)) got.push_back(s);
    if (a.stop_after_hangups > 0 && p.stats().session.hangups >= a.stop_after_hangups) break;
    p.output_bell().wait_for(seen, std::chrono::milliseconds(20));
  }
  p.stop();
  while (p.output().try_pop(s)) got.push_back(s);
  watch.stop();
  const pipeline::ImuPipelineStats st = p.stats();

  std::FILE* f = std::fopen(a.samples.c_str(), "wb");
  if (!f || (!got.empty() && std::fwrite(got.data(), sizeof(ImuSample), got.size(), f) != got.size()) ||
      std::fclose(f) != 0) {
    std::fprintf(stderr, "vm_serial_stream: cannot write %s\n", a.samples.c_str());
    return 1;
  }
  std::FILE* g = std::fopen(a.stats.c_str(), "w");
  if (!g) {
    std::fprintf(stderr, "vm_serial_stream: cannot write %s\n", a.stats.c_str());
    return 1;
  }
  for_each_counter(static_cast<const session::SessionCounters&>(st.session), [&](const CounterInfo& c,
                                                                                 std::uint64_t v) {
    std::fprintf(g, "%.*s %llu\n", static_cast<int>(c.name.size()), c.name.data(), static_cast<unsigned long long>(v));
  });
  std::fprintf(g, "output_dropped %llu\n", static_cast<unsigned long long>(st.output_dropped));
  std::fprintf(g, "note %s\n", note.c_str());
  for (const std::string& e : watch.events()) std::fprintf(g, "%s\n", e.c_str());
  if (!p.error().empty()) std::fprintf(g, "error %s\n", p.error().c_str());
  return std::fclose(g) == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  if (a.rtt > 0) return rtt(a);
  return a.open_only ? open_only(a) : stream(a);
}
