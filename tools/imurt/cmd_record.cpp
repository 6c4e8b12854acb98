// imurt record: handshake, then raw bytes with host timestamps into a capture (docs/driver.md, capture format).
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/pipeline/report.hpp"
#include "imurt/session/session.hpp"
#include "options.hpp"
#include "recording.hpp"
#include "signals.hpp"

namespace imurt::cli {

namespace {
struct RecordOptions {
  std::string port, output;
  std::string can_iface;  ///< --can IFACE: every frame of the bus as a candump -L log instead of an LPBUS capture
  std::uint32_t baud = 921600;
  std::uint32_t rate = 100;
  double duration = 0;
  std::string mask = "0x10005";
  int precision = 32;
  double gyr_scale16 = 100;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt record", what);
}

struct CountingSink final : SampleSink {
  bool on_sample(const ImuSample&) noexcept override { return true; }
};

// Every frame on a SocketCAN interface into a candump -L log (kernel receive times, CLOCK_REALTIME, as candump
// writes them), until Ctrl-C or --duration; the interface going down or away is waited out (reopened).
void run_record_can(const RecordOptions& o) {
  using can_source::LinkStatus;
  can_source::SocketCanLink link(o.can_iface, can_source::SocketCanOptions{{}, true, 1 << 20});
  link.keep_realtime(true);
  if (const Status s = link.open(); !s) fail(s.error().message);
  can_source::CandumpWriter log;
  if (const Status s = log.open(o.output, o.can_iface); !s) fail(s.error().message);
  install_signal_handlers();
  std::fprintf(stderr, "imurt record: %s -> %s (candump -L)\n", o.can_iface.c_str(), o.output.c_str());
  const Nanoseconds end = o.duration > 0 ? monotonic_now() + static_cast<Nanoseconds>(o.duration * 1e9) : 0;
  std::array<can::Frame, 64> frames{};
  std::uint64_t downs = 0, reopens = 0, errors = 0;
  while (!stop_signal_received() && (end == 0 || monotonic_now() < end)) {
    Nanoseconds deadline = monotonic_now() + 100'000'000;
    if (end > 0 && deadline > end) deadline = end;
    if (!link.is_open()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (link.open()) ++reopens;
      continue;
    }
    const can_source::LinkResult r = link.read(frames, deadline);
    if (r.status == LinkStatus::kOk) {
      for (std::size_t i = 0; i < r.frames; ++i) log.write(frames[i], frames[i].rx_time_ns);
    } else if (r.status == LinkStatus::kDown || r.status == LinkStatus::kError) {
      ++(r.status == LinkStatus::kDown ? downs : errors);
      link.close();
    }
  }
  link.close();
  const std::uint64_t lines = log.lines();
  if (const Status s = log.close(); !s) fail(s.error().message);
  std::fprintf(stderr,
               "imurt record: %llu frames recorded into %s (interface down %llu times, reopened %llu, %llu "
               "read errors)\n",
               static_cast<unsigned long long>(lines), o.output.c_str(), static_cast<unsigned long long>(downs),
               static_cast<unsigned long long>(reopens), static_cast<unsigned long long>(errors));
}

void run_record(const RecordOptions& o) {
  if (o.port.empty() == o.can_iface.empty()) fail("give exactly one of --port PORT (LPBUS) or --can IFACE (IG1-CAN)");
  if (!o.can_iface.empty()) {
    run_record_can(o);
    return;
  }
  const auto mask = parse_mask(o.mask);
  if (!mask) fail(mask.error().message);
  session::SessionConfig cfg;
  cfg.format.mask = *mask;
  cfg.format.precision32 = o.precision == 32;
  cfg.format.radians = true;
  cfg.format.gyr_i_rad_scale16 = static_cast<float>(o.gyr_scale16);
  cfg.stream_rate_hz = o.rate;
  cfg.baud = o.baud;
  Recording rec("imurt record", o.output);
  if (const Status s = rec.open(o.port, o.baud); !s) fail(s.error().message);
  CountingSink sink;
  session::Session session(rec.transport(), cfg, sink);
  if (const Status c = rec.connect(session, o.rate); !c) fail(c.error().message);
  std::fprintf(stderr, "imurt record: %s: %s, firmware %s, serial %s -> %s\n", o.port.c_str(),
               session.device().model.c_str(), session.device().firmware.c_str(), session.device().serial.c_str(),
               o.output.c_str());
  const Nanoseconds end = o.duration > 0 ? monotonic_now() + static_cast<Nanoseconds>(o.duration * 1e9) : 0;
  Status r;
  std::atomic<bool> done{false};
  std::thread driver([&] {
    r = session.stream(end);
    done.store(true, std::memory_order_release);
  });
  while (!done.load(std::memory_order_acquire)) {
    if (stop_signal_received()) session.request_stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  driver.join();
  if (const Status s = rec.finish(); !s) fail(s.error().message);
  const session::SessionStats st = session.stats();
  std::fprintf(stderr, "imurt record: %llu bytes, %llu samples recorded into %s\n",
               static_cast<unsigned long long>(rec.bytes_recorded()), static_cast<unsigned long long>(st.samples),
               o.output.c_str());
  std::fputs(pipeline::summary(st, nullptr, "imurt record:   ").c_str(), stderr);
  if (!r) fail(r.error().message);
}
}  // namespace

void register_record(CLI::App& app) {
  auto o = std::make_shared<RecordOptions>();
  CLI::App* c = app.add_subcommand("record", "Configure the device and record its raw bytes with host times");
  add_port_option(*c, o->port, "Serial port or pty", false);
  c->add_option("--can", o->can_iface,
                "Record every frame of this SocketCAN interface as a candump -L log instead (imurt replay FILE "
                "--format candump reads it)");
  c->add_option("-o,--output", o->output, "Capture file (or candump log with --can) to write")->required();
  c->add_option("--duration", o->duration, "Stop after S seconds (0: until Ctrl-C)")
      ->check(number_in(0, kMaxDurationS, "seconds"))
      ->capture_default_str();
  add_baud_rate_options(*c, o->baud, o->rate);
  c->add_option("--mask", o->mask, "Transmit mask, hex")->check(transmit_mask())->capture_default_str();
  c->add_option("--precision", o->precision, "LPBUS data precision: 16 or 32")
      ->check(integer_one_of({16, 32}, "a data precision in bits"))
      ->capture_default_str();
  c->add_option("--gyro-scale16", o->gyr_scale16, "16-bit scale of gyro I in radians mode")
      ->check(number_in(1, kMaxGyroScale16, "a 16-bit scale"))
      ->capture_default_str();
  c->callback([o] { run_record(*o); });
}

}  // namespace imurt::cli
