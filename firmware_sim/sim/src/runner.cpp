#include "imurt/sim/runner.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <span>
#include <utility>
#include <vector>

#include "imurt/capture/capture.hpp"
#include "imurt/core/types.hpp"
#include "imurt/output/output_file.hpp"
#include "imurt/sim/generator.hpp"

namespace imurt::sim {

namespace {
timespec to_timespec(Nanoseconds ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000LL);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000LL);
  return ts;
}

// "<what>: <strerror(errno)>", with errno as the code; call before anything that may change errno.
Unexpected errno_fail(const std::string& what) {
  const int e = errno;
  return fail(what + ": " + std::strerror(e), e);
}
}  // namespace

// ---- Pty ------------------------------------------------------------------------------------------------------

Status Pty::open() {
  close();
  const int fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return errno_fail("posix_openpt");
  if (grantpt(fd) != 0 || unlockpt(fd) != 0) {
    Unexpected u = errno_fail("grantpt/unlockpt");
    ::close(fd);
    return u;
  }
  char name[128];
  if (ptsname_r(fd, name, sizeof name) != 0) {
    Unexpected u = errno_fail("ptsname_r");
    ::close(fd);
    return u;
  }
  // Raw mode on the pair: no CR/LF translation, no echo, no XON/XOFF (the termios of the master is the slave's).
  termios tio{};
  if (tcgetattr(fd, &tio) == 0) {
    cfmakeraw(&tio);
    tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    cfsetispeed(&tio, B921600);
    cfsetospeed(&tio, B921600);
    tcsetattr(fd, TCSANOW, &tio);
  }
  fd_ = fd;
  slave_ = name;
  return {};
}

void Pty::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status update_symlink(const std::string& link, const std::string& target) {
  struct stat st {};
  if (lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    return fail(link + ": exists and is not a symlink; refusing to replace it");
  const std::string tmp = link + ".tmp." + std::to_string(getpid());
  ::unlink(tmp.c_str());
  if (::symlink(target.c_str(), tmp.c_str()) != 0) return errno_fail(tmp + ": symlink");
  if (::rename(tmp.c_str(), link.c_str()) != 0) {
    Unexpected u = errno_fail(link + ": rename");
    ::unlink(tmp.c_str());
    return u;
  }
  return {};
}

// ---- Unix socket client ---------------------------------------------------------------------------------------

Status SocketLink::open(const std::string& path) {
  close();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path)
    return fail("--connect " + path + ": a socket path must have 1 to " + std::to_string(sizeof addr.sun_path - 1) +
                " characters");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return errno_fail("socket(AF_UNIX)");
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    Unexpected u = errno_fail("--connect " + path + ": cannot connect");
    ::close(fd);
    return u;
  }
  // Non-blocking after the connect: a peer that stops reading fills the socket and the rest is dropped, as a
  // UART with nobody reading would.
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) {
    Unexpected u = errno_fail("--connect " + path + ": fcntl(O_NONBLOCK)");
    ::close(fd);
    return u;
  }
  fd_ = fd;
  return {};
}

void SocketLink::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

// ---- Truth writer -----------------------------------------------------------------------------------------------

WireTruthWriter::~WireTruthWriter() {
  if (f_) std::fclose(f_);
}

Status WireTruthWriter::open(const std::string& path) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) return errno_fail(path + ": cannot open for writing");
  path_ = path;
  std::setvbuf(f_, nullptr, _IOFBF, 1 << 20);
  std::fputs(
      "frame,ticks,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,sent,intact,power_cycle,undetectable,aux,qw,qx,qy,qz,mag_x,"
      "mag_y,mag_z,temp_c\n",
      f_);
  return {};
}

void WireTruthWriter::write(const WireTruth& t, FrameFate fate, std::uint64_t power_cycle, bool undetectable) {
  if (!f_) return;
  const ImuSample& s = t.sample;
  const int sent = fate == FrameFate::kIntact || fate == FrameFate::kCorrupted ? 1 : 0;
  std::fprintf(f_, "%llu,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d,%llu,%d", static_cast<unsigned long long>(t.frame),
               t.ticks, static_cast<double>(s.acc[0]), static_cast<double>(s.acc[1]), static_cast<double>(s.acc[2]),
               static_cast<double>(s.gyr[0]), static_cast<double>(s.gyr[1]), static_cast<double>(s.gyr[2]), sent,
               fate == FrameFate::kIntact ? 1 : 0, static_cast<unsigned long long>(power_cycle),
               fate == FrameFate::kCorrupted && undetectable ? 1 : 0);
  const AuxSample& a = t.aux;
  std::fprintf(f_, ",%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", a.flags, static_cast<double>(a.quaternion[0]),
               static_cast<double>(a.quaternion[1]), static_cast<double>(a.quaternion[2]),
               static_cast<double>(a.quaternion[3]), static_cast<double>(a.mag[0]), static_cast<double>(a.mag[1]),
               static_cast<double>(a.mag[2]), static_cast<double>(a.temperature_c));
}

Status WireTruthWriter::close() {
  if (!f_) return {};
  const bool bad = std::ferror(f_) != 0;
  const int rc = std::fclose(f_);
  f_ = nullptr;
  if (bad || rc != 0) return fail(path_ + ": write failed");
  return {};
}

// ---- Run loop ---------------------------------------------------------------------------------------------------

namespace {

struct Outputs {
  WireTruthWriter truth;
  MotionCsvWriter motion;
  bool want_truth = false, want_motion = false;
};

Status open_outputs(const RunOptions& opt, Outputs& o) {
  if (!opt.truth_path.empty()) {
    if (Status s = o.truth.open(opt.truth_path); !s) return s;
    o.want_truth = true;
  }
  if (!opt.motion_path.empty()) {
    if (Status s = o.motion.open(opt.motion_path); !s) return s;
    o.want_motion = true;
  }
  return {};
}

// Closes every output even after a failure; the error reported is the last file's (fault log, motion, truth).
Status finish(const SimConfig& cfg, const RunOptions& opt, Outputs& o, const RunResult& res) {
  Status truth = o.truth.close();
  Status motion = o.motion.close();
  if (!opt.fault_log_path.empty()) {
    std::FILE* f = std::fopen(opt.fault_log_path.c_str(), "w");
    if (!f) return errno_fail(opt.fault_log_path + ": cannot open for writing");
    const std::string y = fault_log_yaml(res.faults, cfg.faults);
    const bool wrote = std::fwrite(y.data(), 1, y.size(), f) == y.size();
    if (std::fclose(f) != 0 || !wrote) return fail(opt.fault_log_path + ": write failed");
  }
  if (!motion) return motion;
  return truth;
}

// Writes as much of buf as the non-blocking pty takes; returns bytes written (a full pty drops the rest, as a
// UART with nobody reading would).
std::size_t write_some(int fd, const std::uint8_t* p, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    // send() with MSG_NOSIGNAL on a socket: a peer that went away is EPIPE, not a SIGPIPE that ends the run.
    ssize_t w = ::send(fd, p + done, n - done, MSG_NOSIGNAL);
    if (w < 0 && errno == ENOTSOCK) w = ::write(fd, p + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    break;  // EAGAIN (full), EIO (no slave open), EPIPE (peer gone): the rest is lost
  }
  return done;
}

// The file of `--out`: a capture (header: the device's power-up data format, stream rate and identity; records
// without host times, since nothing received the bytes) or, with out_raw, the bare byte stream. An
// output::OutputFile (kReplace): written beside the target and renamed over it on success, so a failed or
// interrupted run leaves an existing file as it was; a FIFO or /dev/null is written in place, a symlink through to
// the file it names.
class OutFile {
 public:
  OutFile() = default;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  ~OutFile() { cap_.abandon(); }  // a run that did not commit: the capture goes (CaptureWriter would keep it)

  Status open(const std::string& path, bool raw, const capture::CaptureInfo& info) {
    path_ = path;
    raw_ = raw;
    if (raw_) {
      auto o = output::OutputFile::open(path);
      if (!o) return fail(o.error());
      raw_out_ = std::move(*o);
      std::setvbuf(raw_out_.file(), nullptr, _IOFBF, 1 << 20);
    } else if (Status s = cap_.open(path, info, output::Mode::kReplace); !s) {
      return fail(path_ + ": cannot open for writing: " + std::strerror(s.error().code), s.error().code);
    }
    batch_.reserve(kBatch);
    return {};
  }

  Status write(std::span<const std::uint8_t> bytes) {
    if (raw_) {
      if (!raw_out_.write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())))
        return errno_fail(path_ + ": write failed");
      return {};
    }
    batch_.insert(batch_.end(), bytes.begin(), bytes.end());
    return batch_.size() >= kBatch ? flush_batch() : Status{};
  }

  // Flushes, closes and renames into place; the error names the user's path.
  Status commit() {
    if (raw_) return raw_out_.is_open() ? raw_out_.commit() : Status{};
    if (!cap_.is_open()) return {};
    if (Status s = flush_batch(); !s) return s;
    if (Status s = cap_.close(); !s)
      return fail(path_ + ": write failed: " + std::strerror(s.error().code), s.error().code);
    return {};
  }

 private:
  static constexpr std::size_t kBatch = 1 << 16;  // bytes per capture record
  Status flush_batch() {
    if (batch_.empty()) return {};
    Status s = cap_.write(0, std::span<const std::uint8_t>(batch_.data(), batch_.size()));
    batch_.clear();
    if (!s) return fail(path_ + ": write failed: " + std::strerror(s.error().code), s.error().code);
    return {};
  }
  std::string path_;
  bool raw_ = false;
  output::OutputFile raw_out_;  // raw_: the byte stream; its destructor drops an uncommitted one
  capture::CaptureWriter cap_;  // else the capture (kReplace)
  std::vector<std::uint8_t> batch_;
};

}  // namespace

Expected<RunResult> run_simulation(const SimConfig& cfg, const RunOptions& opt) {
  auto stopped = [stop = opt.stop] { return stop && stop->load(std::memory_order_relaxed); };
  RunResult res;
  const auto wall0 = monotonic_now();
  Generator gen(cfg, /*with_gyro2=*/true);
  Device dev(cfg);
  FaultInjector inj(cfg.faults, derive_seed(cfg.seed, 4));
  Outputs outs;
  if (Status s = open_outputs(opt, outs); !s) return fail(std::move(s).error());
  const double drift = 1.0 + cfg.faults.clock_drift_ppm * 1e-6;  // sensor seconds per real second
  const FaultConfig& fc = cfg.faults;
  const bool disconnects = fc.disconnect_after_s > 0;

  std::vector<std::uint8_t> frame(lpbus::kMaxEncodedFrame), out, replies, inbuf(4096);
  out.reserve(1 << 16);
  TrueSample ts;
  RawSample rs;
  WireTruth wt;
  bool connected = true;
  double next_disconnect = fc.disconnect_after_s, reappear_at = 0;
  const bool reboots = fc.reboot_every_s > 0;
  double next_reboot = fc.reboot_every_s;
  // A reappearance: counted, and another unit answers from now on when the configuration says so.
  auto reappeared = [&] {
    ++inj.counters().reappears;
    if (!fc.reappear_serial.empty()) {
      dev.set_serial(fc.reappear_serial);
      ++inj.counters().reappears_foreign;
    }
  };

  // Emits one sample (data frame if streaming) into out; returns the fate for the truth file.
  auto produce = [&](double real_t, std::vector<std::uint8_t>& sink, FrameFate& fate) -> bool {
    const std::size_t n = dev.on_sample(ts, rs, frame, outs.want_truth ? &wt : nullptr);
    if (n == 0) return false;
    fate = inj.process(std::span<const std::uint8_t>(frame.data(), n), real_t, true, sink);
    return true;
  };

  if (!opt.pty) {
    // ---- File: as fast as possible; time is the sensor's own (no host input).
    if (gen.total_samples() == 0) return fail("--duration 0 (endless) needs --pty; give a duration for --out");
    capture::CaptureInfo info;
    info.format = dev.format();
    if (cfg.rate_hz == std::floor(cfg.rate_hz) && cfg.rate_hz <= 1e6)
      info.stream_rate_hz = static_cast<std::uint32_t>(cfg.rate_hz);  // else 0: the readers infer it or ask
    info.device.model = cfg.device.model;
    info.device.firmware = cfg.device.firmware;
    info.device.serial = cfg.device.serial;
    OutFile f;
    if (Status s = f.open(opt.out_path, opt.out_raw, info); !s) return fail(std::move(s).error());
    while (!stopped() && gen.next(ts, rs)) {
      ++res.samples;
      const double real_t = ts.t / drift;
      if (outs.want_motion) outs.motion.write(ts);
      if (disconnects) {
        if (connected && real_t + 1e-9 >= next_disconnect) {
          connected = false;
          reappear_at = real_t + fc.reappear_after_s;
          ++inj.counters().disconnects;
        }
        if (!connected && real_t + 1e-9 >= reappear_at) {
          connected = true;
          next_disconnect = real_t + fc.disconnect_after_s;
          dev.power_cycle(ts.t);
          reappeared();
        }
      }
      if (reboots && real_t + 1e-9 >= next_reboot) {
        if (connected) {
          dev.power_cycle(ts.t);
          ++inj.counters().reboots;
        }
        next_reboot += fc.reboot_every_s;  // a reboot due while unplugged is none
      }
      if (!connected) continue;
      FrameFate fate{};
      out.clear();
      if (produce(real_t, out, fate)) {
        inj.garble(std::span<std::uint8_t>(out.data(), out.size()));
        if (outs.want_truth) outs.truth.write(wt, fate, dev.counters().power_cycles, inj.last_undetectable());
        if (!out.empty())
          if (Status s = f.write(std::span<const std::uint8_t>(out.data(), out.size())); !s)
            return fail(std::move(s).error());
        res.bytes_written += out.size();
      }
    }
    res.faults = inj.counters();
    res.device = dev.counters();
    res.elapsed_s = static_cast<double>(monotonic_now() - wall0) * 1e-9;
    // The truth files and the fault log first: if one of them fails, the capture is abandoned (an existing file at
    // its path stays as it was).
    if (Status s = finish(cfg, opt, outs, res); !s) return fail(std::move(s).error());
    if (Status s = f.commit(); !s) return fail(std::move(s).error());
    return res;
  }

  // ---- Pty or socket: real-time pacing at the stream rate.
  Pty pty;
  SocketLink sock;
  const bool on_socket = !opt.connect_path.empty();
  auto link_fd = [&] { return on_socket ? sock.fd() : pty.fd(); };
  auto bring_up = [&]() -> Status {
    if (on_socket) {
      if (Status s = sock.open(opt.connect_path); !s) return s;
    } else {
      if (Status s = pty.open(); !s) return s;
      if (!opt.link_path.empty()) {
        if (Status s = update_symlink(opt.link_path, pty.slave_path()); !s) return s;
      }
    }
    if (opt.info) {
      if (on_socket)
        std::fprintf(opt.info, "connected: %s\n", opt.connect_path.c_str());
      else
        std::fprintf(opt.info, "pty: %s\n", pty.slave_path().c_str());
      std::fflush(opt.info);
    }
    return {};
  };
  auto take_down = [&]() {
    pty.close();
    sock.close();
    if (!opt.link_path.empty()) ::unlink(opt.link_path.c_str());
  };
  if (Status s = bring_up(); !s) return fail(std::move(s).error());

  const Nanoseconds t_start = monotonic_now();
  Status up;  // the failed re-appearance that ended the run, if one did
  auto service_input = [&](double real_t) {
    // Reads whatever the host sent and answers it.
    for (;;) {
      const ssize_t r = ::read(link_fd(), inbuf.data(), inbuf.size());
      if (r <= 0) break;
      if (fc.baud_mismatch) continue;  // framing errors at the wrong baud: the device understands nothing
      replies.clear();
      dev.receive(std::span<const std::uint8_t>(inbuf.data(), static_cast<std::size_t>(r)), replies);
      if (replies.empty()) continue;
      out.clear();
      // Each reply frame goes through the injector separately so replies are counted per frame.
      std::size_t pos = 0;
      while (pos + lpbus::kHeaderSize <= replies.size()) {
        const std::size_t len = replies[pos + 5] | (static_cast<std::size_t>(replies[pos + 6]) << 8);
        const std::size_t n = lpbus::frame_size(len);
        inj.process(std::span<const std::uint8_t>(replies.data() + pos, n), real_t, false, out);
        pos += n;
      }
      res.bytes_written += write_some(link_fd(), out.data(), out.size());
      if (dev.stream_hz() != gen.rate()) gen.set_rate(dev.stream_hz());
    }
  };

  while (up && !stopped()) {
    // Wait for the next sample's deadline, answering host commands meanwhile.
    for (;;) {
      if (stopped()) break;
      const double t_next = gen.next_time();
      const Nanoseconds deadline = t_start + static_cast<Nanoseconds>(std::llround(t_next / drift * 1e9));
      const Nanoseconds now = monotonic_now();
      if (now >= deadline) break;
      if (!connected) {
        const timespec ts_abs = to_timespec(deadline);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts_abs, nullptr);
        continue;
      }
      pollfd pfd{link_fd(), POLLIN, 0};
      const timespec rel = to_timespec(deadline - now);
      const int pr = ppoll(&pfd, 1, &rel, nullptr);
      if (pr > 0 && (pfd.revents & POLLIN) && (pfd.revents & POLLHUP) == 0) {
        service_input(static_cast<double>(monotonic_now() - t_start) * 1e-9);
      } else if (pr > 0) {
        // POLLHUP: no slave open (pty) or the peer closed (socket). Nothing to read until the next sample; sleep to
        // the deadline.
        const timespec ts_abs = to_timespec(deadline);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts_abs, nullptr);
      }
    }
    if (stopped()) break;
    const double real_t = static_cast<double>(monotonic_now() - t_start) * 1e-9;
    if (disconnects) {
      // Scheduled from the nominal times (not from when the loop got to them): a loaded host does not stretch the
      // cycle, so N cycles take N (S + R) seconds.
      if (connected && real_t + 1e-9 >= next_disconnect) {
        take_down();
        connected = false;
        reappear_at = next_disconnect + fc.reappear_after_s;
        ++inj.counters().disconnects;
      }
      if (!connected && real_t + 1e-9 >= reappear_at) {
        if (up = bring_up(); !up) break;
        connected = true;
        next_disconnect = reappear_at + fc.disconnect_after_s;
        dev.power_cycle(gen.next_time());
        if (dev.stream_hz() != gen.rate()) gen.set_rate(dev.stream_hz());
        reappeared();
        inj.counters().reappear_mono_ns.push_back(monotonic_now());
      }
    }
    if (reboots && real_t + 1e-9 >= next_reboot) {
      if (connected) {
        dev.power_cycle(gen.next_time());  // the link stays: only the sensor restarts (counter, unsaved settings)
        if (dev.stream_hz() != gen.rate()) gen.set_rate(dev.stream_hz());
        ++inj.counters().reboots;
        inj.counters().reboot_mono_ns.push_back(monotonic_now());
      }
      next_reboot += fc.reboot_every_s;  // a reboot due while unplugged is none
    }
    if (!gen.next(ts, rs)) break;
    ++res.samples;
    if (outs.want_motion) outs.motion.write(ts);
    if (!connected) continue;
    FrameFate fate{};
    out.clear();
    if (produce(real_t, out, fate)) {
      inj.garble(std::span<std::uint8_t>(out.data(), out.size()));
      const std::size_t w = write_some(link_fd(), out.data(), out.size());
      res.bytes_written += w;
      if (w < out.size() && (fate == FrameFate::kIntact || fate == FrameFate::kCorrupted)) {
        inj.mark_unsent(fate);
        fate = FrameFate::kUnsent;
      }
      if (outs.want_truth) outs.truth.write(wt, fate, dev.counters().power_cycles, inj.last_undetectable());
    }
  }
  take_down();
  res.faults = inj.counters();
  res.device = dev.counters();
  res.elapsed_s = static_cast<double>(monotonic_now() - wall0) * 1e-9;
  if (Status s = finish(cfg, opt, outs, res); !s) return fail(std::move(s).error());
  if (!up) return fail(std::move(up).error());
  return res;
}

}  // namespace imurt::sim
