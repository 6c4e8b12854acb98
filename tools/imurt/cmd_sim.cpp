// imurt sim: the simulated IG1 on a pty (real time) or into a file (as fast as possible). Logic: imurt::sim.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "can_options.hpp"
#include "cli_options.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "imurt/sim/can_runner.hpp"
#include "imurt/sim/config.hpp"
#include "imurt/sim/limits.hpp"
#include "imurt/sim/runner.hpp"
#include "signals.hpp"

namespace imurt::cli {
namespace {

struct SimArgs {
  bool pty = false, dump_config = false, drop_xonxoff = false, raw = false;
  std::string link, connect, out, config, truth, motion, params, fault_log, profile, mask;
  double rate = 0, duration = -1;
  std::uint64_t seed = 0;
  std::uint32_t start_ticks = 0;
  int precision = 0;
  int face_cycles = 1;
  double acc_noise = -1, acc_rw = -1, gyro_noise = -1, gyro_rw = -1;
  // the CAN output
  std::string candump, can_iface, can_log_iface = "can0";
  CanFlags can;
  std::uint32_t can_heartbeat = 1;
  double can_drop_rate = 0, can_error_every = 0, can_jitter = 0;
  int can_foreign_node = 0;
  double bit_error_rate = -1, drop_rate = -1, garbage_every = -1, stall = -1, stall_every = -1, disconnect_after = -1,
         reappear_after = -1, clock_drift_ppm = 0, reboot_every = -1;
  std::string reappear_serial;
  bool baud_mismatch = false;
};

[[noreturn]] void fail(const std::string& what) {
  fail_command("imurt sim", what);
}

std::string text_of(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// The IG1-CAN output of the same model: a candump -L log, or frames on a SocketCAN interface.
void run_can(const SimArgs& a, const sim::SimConfig& cfg, const std::string& yaml) {
  if (a.pty || !a.out.empty() || !a.link.empty()) fail("--candump / --can replace --pty, --out and --link");
  if (!a.candump.empty() && !a.can_iface.empty()) fail("give one of --candump FILE or --can IFACE");
  const double whole = std::round(cfg.rate_hz);
  if (whole < 1 || whole > 1000 || whole != cfg.rate_hz)
    fail("--rate " + text_of(cfg.rate_hz) + ": the CAN output needs a whole rate of 1..1000 Hz");
  auto can = can_config(a.can, static_cast<std::uint32_t>(whole));
  if (!can) fail(can.error().message);
  if (!a.params.empty()) {
    std::FILE* p = std::fopen(a.params.c_str(), "w");
    if (!p || std::fputs(yaml.c_str(), p) < 0 || std::fclose(p) != 0) fail(a.params + ": cannot write the parameters");
  }
  sim::CanRunOptions opt;
  opt.can = *can;
  opt.candump_path = a.candump;
  opt.iface = a.can_iface;
  opt.log_iface = a.can_log_iface;
  opt.heartbeat_code = a.can_heartbeat;
  opt.faults.drop_rate = a.can_drop_rate;
  opt.faults.error_every_s = a.can_error_every;
  opt.faults.foreign_node = static_cast<std::uint8_t>(a.can_foreign_node);
  opt.jitter_s = a.can_jitter;
  opt.truth_path = a.truth;
  opt.motion_path = a.motion;
  opt.stop = &stop_flag();
  install_signal_handlers({.ignore_sigpipe = true});
  std::fprintf(stderr, "imurt sim: CAN output: %s\n", describe(*can).c_str());
  const Expected<sim::CanRunResult> run = sim::run_can_simulation(cfg, opt);
  if (!run) fail(run.error().message);
  const sim::CanRunResult& r = *run;
  std::fprintf(stderr,
               "imurt sim: %llu samples, %llu cycles intact, %llu frames sent (%llu dropped, %llu unsent; %llu "
               "heartbeats, %llu error frames, %llu foreign) in %.3f s\n",
               static_cast<unsigned long long>(r.samples), static_cast<unsigned long long>(r.cycles_intact),
               static_cast<unsigned long long>(r.frames_sent), static_cast<unsigned long long>(r.frames_dropped),
               static_cast<unsigned long long>(r.frames_unsent), static_cast<unsigned long long>(r.heartbeats),
               static_cast<unsigned long long>(r.error_frames), static_cast<unsigned long long>(r.foreign_frames),
               r.elapsed_s);
}

void run(const SimArgs& a, const CLI::App& cmd) {
  sim::SimConfig cfg = sim::default_config();
  if (!a.config.empty()) {
    auto loaded = sim::load_sim_config(a.config);
    if (!loaded) fail(loaded.error().message);
    cfg = *loaded;
  }
  // Command-line flags override the file.
  auto given = [&](const char* name) { return cmd.count(name) > 0; };
  if (given("--rate")) cfg.rate_hz = a.rate;
  if (given("--duration")) cfg.duration_s = a.duration;
  if (given("--seed")) cfg.seed = a.seed;
  if (given("--profile") && !sim::parse_profile(a.profile, cfg.profile.type))
    fail("--profile: expected static, six-face, multi-pose or turntable, got '" + a.profile + "'");
  if (given("--face-cycles")) cfg.profile.face_cycles = a.face_cycles;
  if (given("--precision")) cfg.device.precision32 = a.precision == 32;
  if (given("--mask")) {
    char* end = nullptr;
    const unsigned long m = std::strtoul(a.mask.c_str(), &end, 16);
    if (a.mask.empty() || *end != '\0' || m > 0x1FFFF)
      fail("--mask: expected a hex transmit mask <= 1FFFF, got '" + a.mask + "'");
    cfg.device.transmit_mask = static_cast<std::uint32_t>(m);
  }
  if (given("--start-ticks")) cfg.device.start_ticks = a.start_ticks;
  if (given("--acc-noise")) cfg.acc.noise_density = a.acc_noise;
  if (given("--acc-rw")) cfg.acc.random_walk = a.acc_rw;
  if (given("--gyro-noise")) cfg.gyr.noise_density = a.gyro_noise;
  if (given("--gyro-rw")) cfg.gyr.random_walk = a.gyro_rw;
  sim::FaultConfig& f = cfg.faults;
  if (given("--bit-error-rate")) f.bit_error_rate = a.bit_error_rate;
  if (given("--drop-rate")) f.drop_rate = a.drop_rate;
  if (given("--drop-xonxoff")) f.drop_xonxoff = true;
  if (given("--garbage-every")) f.garbage_every_s = a.garbage_every;
  if (given("--stall")) f.stall_s = a.stall;
  if (given("--stall-every")) f.stall_every_s = a.stall_every;
  if (given("--disconnect-after")) f.disconnect_after_s = a.disconnect_after;
  if (given("--reappear-after")) f.reappear_after_s = a.reappear_after;
  if (given("--reappear-serial")) f.reappear_serial = a.reappear_serial;
  if (given("--reboot-every")) f.reboot_every_s = a.reboot_every;
  if (given("--baud-mismatch")) f.baud_mismatch = true;
  if (given("--clock-drift-ppm")) f.clock_drift_ppm = a.clock_drift_ppm;
  if (const Status s = sim::validate(cfg); !s) fail("effective configuration: " + s.error().message);

  const std::string yaml = sim::to_yaml(cfg);
  if (a.dump_config) {
    std::fputs(yaml.c_str(), stdout);
    return;
  }
  if (!a.candump.empty() || !a.can_iface.empty()) {
    run_can(a, cfg, yaml);
    return;
  }
  for (const char* flag : {"--can-mode", "--can-node-id", "--can-start-id", "--can-precision", "--can-mapping",
                           "--can-scales", "--gyro-unit", "--can-iface-name", "--can-heartbeat", "--can-drop-rate",
                           "--can-error-every", "--can-foreign-node", "--can-jitter"}) {
    if (given(flag)) fail(std::string(flag) + " is a CAN output setting: add --candump FILE or --can IFACE");
  }
  if (static_cast<int>(a.pty) + static_cast<int>(!a.connect.empty()) + static_cast<int>(!a.out.empty()) != 1)
    fail("give exactly one of --pty, --connect SOCKET or --out FILE (or --candump FILE / --can IFACE)");
  if (!a.link.empty() && !a.pty) fail("--link needs --pty");
  if (a.raw && a.out.empty()) fail("--raw needs --out FILE");
  if (!a.params.empty()) {
    std::FILE* p = std::fopen(a.params.c_str(), "w");
    if (!p || std::fputs(yaml.c_str(), p) < 0 || std::fclose(p) != 0) fail(a.params + ": cannot write the parameters");
  }
  sim::RunOptions opt;
  opt.pty = a.pty || !a.connect.empty();
  opt.connect_path = a.connect;
  opt.link_path = a.link;
  opt.out_path = a.out;
  opt.out_raw = a.raw;
  opt.truth_path = a.truth;
  opt.motion_path = a.motion;
  opt.fault_log_path = a.fault_log;
  opt.stop = &stop_flag();
  install_signal_handlers({.ignore_sigpipe = true});
  const Expected<sim::RunResult> run = sim::run_simulation(cfg, opt);
  if (!run) fail(run.error().message);
  const sim::RunResult& res = *run;
  const sim::FaultCounters& c = res.faults;
  std::fprintf(stderr,
               "imurt sim: %llu samples, %llu data frames (%llu intact, %llu corrupted, %llu stalled, %llu unsent), "
               "%llu bytes in %.3f s\n",
               static_cast<unsigned long long>(res.samples), static_cast<unsigned long long>(c.frames_total),
               static_cast<unsigned long long>(c.frames_intact), static_cast<unsigned long long>(c.frames_corrupted),
               static_cast<unsigned long long>(c.frames_stalled), static_cast<unsigned long long>(c.frames_unsent),
               static_cast<unsigned long long>(res.bytes_written), res.elapsed_s);
}

}  // namespace

void register_sim(CLI::App& app) {
  namespace L = sim::limits;  // the YAML keys' ranges: a flag accepts what its key accepts
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand("sim", "Simulated IG1 speaking LPBUS on a pseudo-terminal or into a file");
  cmd->footer(
      "Noise flags are continuous-time densities in SI units and override --config. "
      "See docs/simulator.md for the YAML reference.");
  cmd->add_flag("--pty", a->pty, "Serve on a pseudo-terminal, paced in real time; prints 'pty: /dev/pts/N' first");
  cmd->add_option("--link", a->link, "With --pty: keep a stable symlink PATH to the current slave");
  cmd->add_option("--connect", a->connect,
                  "Serve on the Unix stream socket SOCKET (connect to a listening peer, e.g. QEMU's usb-serial "
                  "chardev), paced in real time; prints 'connected: SOCKET' first. With --disconnect-after the "
                  "socket closes and reconnects: the guest's USB device unplugs and comes back");
  cmd->add_option("--out", a->out,
                  "Write the device's byte stream to FILE as fast as possible: a capture (header with the data "
                  "format, rate and identity), read by replay, allan and calib without flags");
  cmd->add_flag("--raw", a->raw, "With --out: a bare LPBUS byte dump (no capture header), as a logger would write");
  cmd->add_option("--rate", a->rate, "Sample/stream rate at power-up, Hz (default 100)")->check(number_in(L::kRateHz));
  cmd->add_option("--duration", a->duration,
                  "Seconds to run (default: the profile's length, static 60 s; 0 with --pty: until SIGINT/SIGTERM)")
      ->check(number_in(L::kDurationS));
  cmd->add_option("--profile", a->profile, "static | six-face | multi-pose | turntable");
  cmd->add_option("--config", a->config, "YAML configuration (docs/simulator.md)");
  cmd->add_option("--face-cycles", a->face_cycles, "Six-face: repeat the six-face sequence N times (default 1)")
      ->check(integer_in(L::kFaceCycles));
  cmd->add_option("--seed", a->seed, "Random seed (same seed, same output)")
      ->check(unsigned_in(~std::uint64_t{0}, "a seed"));
  cmd->add_option("--truth", a->truth, "CSV of every data frame: ticks, decoded SI acc/gyro raw, sent, intact");
  cmd->add_option("--motion", a->motion, "CSV of the true motion per sample");
  cmd->add_option("--params", a->params, "Write the effective parameters (YAML ground truth) to FILE");
  cmd->add_option("--acc-noise", a->acc_noise, "Accelerometer white noise density, m/s^2/sqrt(Hz)")
      ->check(number_in(L::kNoise));
  cmd->add_option("--acc-rw", a->acc_rw, "Accelerometer bias random walk, m/s^3/sqrt(Hz)")->check(number_in(L::kNoise));
  cmd->add_option("--gyro-noise", a->gyro_noise, "Gyroscope white noise density, rad/s/sqrt(Hz)")
      ->check(number_in(L::kNoise));
  cmd->add_option("--gyro-rw", a->gyro_rw, "Gyroscope bias random walk, rad/s^2/sqrt(Hz)")->check(number_in(L::kNoise));
  cmd->add_option("--precision", a->precision, "LPBUS data precision at power-up: 16 or 32")
      ->check(integer_one_of({16, 32}, "a data precision in bits"));
  cmd->add_option("--mask", a->mask, "Transmit mask at power-up, hex (default 1080D)");
  cmd->add_option("--start-ticks", a->start_ticks, "Timestamp counter at power-up (near 4294967295 to test the wrap)")
      ->check(integer_in(L::kStartTicks));
  cmd->add_option("--bit-error-rate", a->bit_error_rate, "Probability per byte of one flipped bit")
      ->check(number_in(L::kProbability));
  cmd->add_option("--drop-rate", a->drop_rate, "Probability per byte of being dropped")
      ->check(number_in(L::kProbability));
  cmd->add_flag("--drop-xonxoff", a->drop_xonxoff, "Drop every 0x11/0x13 byte, as XON/XOFF flow control does");
  cmd->add_option("--garbage-every", a->garbage_every, "A burst of random bytes between frames every S seconds")
      ->check(number_in(L::kFaultTimeS));
  cmd->add_option("--stall", a->stall, "No output for S seconds ...")->check(number_in(L::kFaultTimeS));
  cmd->add_option("--stall-every", a->stall_every, "... every P seconds")->check(number_in(L::kFaultTimeS));
  cmd->add_option("--disconnect-after", a->disconnect_after, "Close the pty (device off) after S seconds connected")
      ->check(number_in(L::kFaultTimeS));
  cmd->add_option("--reappear-after", a->reappear_after, "Re-create it (device powers up) S seconds later")
      ->check(number_in(L::kFaultTimeS));
  cmd->add_option("--reappear-serial", a->reappear_serial,
                  "After a reappearance another unit answers: GET_SERIAL_NUMBER reports this serial");
  cmd->add_option("--reboot-every", a->reboot_every,
                  "The sensor reboots (power-up settings, counter restarts) every S seconds, the link kept open")
      ->check(number_in(L::kFaultTimeS));
  cmd->add_flag("--baud-mismatch", a->baud_mismatch,
                "The line runs at a wrong baud: every byte out garbled, the host's bytes not understood");
  cmd->add_option("--clock-drift-ppm", a->clock_drift_ppm, "Sensor clock runs fast (+) or slow (-) by P ppm")
      ->check(number_in(L::kClockDriftPpm));
  cmd->add_option("--fault-log", a->fault_log, "Write the fault counters (YAML) to FILE at exit");
  cmd->add_flag("--dump-config", a->dump_config, "Print the effective configuration (YAML) and exit");
  cmd->add_option("--candump", a->candump,
                  "IG1-CAN output: write the CAN frames of the same model as a candump -L log to FILE (as fast as "
                  "possible); --truth then has one row per cycle (docs/can.md)");
  cmd->add_option("--can", a->can_iface,
                  "IG1-CAN output: send the CAN frames on this SocketCAN interface in real time");
  add_can_options(*cmd, a->can);
  cmd->add_option("--can-iface-name", a->can_log_iface, "Interface name on the candump log's lines (default can0)");
  cmd->add_option("--can-heartbeat", a->can_heartbeat,
                  "Heartbeat period code (SET_CAN_HEARTBEAT): 0, 1, 2, 5, 10 = 0.5, 1, 2, 5, 10 s (default 1)")
      ->check(can_heartbeat_code());
  cmd->add_option("--can-drop-rate", a->can_drop_rate, "Probability per CAN data frame of not being sent")
      ->check(number_in(L::kProbability));
  cmd->add_option("--can-error-every", a->can_error_every,
                  "An error frame (bus error, error passive, lost arbitration in turn) every S seconds")
      ->check(number_in(0, 1e6, "seconds"));
  cmd->add_option("--can-foreign-node", a->can_foreign_node, "Also send every cycle as this other node id (1..127)")
      ->check(integer_in(0, 127, "a CAN node id (0: none)"));
  cmd->add_option("--can-jitter", a->can_jitter, "candump log: receive delay uniform in [0, S] per cycle")
      ->check(number_in(0, 1, "seconds"));
  cmd->callback([a, cmd] { run(*a, *cmd); });
}

}  // namespace imurt::cli
