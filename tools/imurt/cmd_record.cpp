// imurt record: handshake, then raw bytes with host timestamps into a capture (docs/driver.md, capture format).
#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "cli_options.hpp"
#include "commands.hpp"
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

void run_record(const RecordOptions& o) {
  const auto mask = parse_mask(o.mask);
  if (!mask) fail(mask.error().message);
  if (const Status b = check_ig1_baud(o.baud); !b) fail(b.error().message);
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
  add_port_option(*c, o->port, "Serial port or pty");
  c->add_option("-o,--output", o->output, "Capture file to write")->required();
  c->add_option("--duration", o->duration, "Stop after S seconds (0: until Ctrl-C)")->capture_default_str();
  add_baud_rate_options(*c, o->baud, o->rate);
  c->add_option("--mask", o->mask, "Transmit mask, hex")->capture_default_str();
  c->add_option("--precision", o->precision, "LPBUS data precision: 16 or 32")
      ->check(CLI::IsMember({16, 32}))
      ->capture_default_str();
  c->add_option("--gyro-scale16", o->gyr_scale16, "16-bit scale of gyro I in radians mode")->capture_default_str();
  c->callback([o] { run_record(*o); });
}

}  // namespace imurt::cli
