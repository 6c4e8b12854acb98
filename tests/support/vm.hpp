// The test VM (docs/driver.md "The VM tier"): Debian's own kernel under qemu-system-x86_64 with a small initramfs
// (tests/vm/make-initramfs.sh). The guest mounts the host's root file system read-only over virtio-9p and chroots
// into it, so it runs the host's own build and tools (modprobe, ip, udevadm) on a kernel that has the drivers this
// machine's kernel lacks: ftdi_sio behind QEMU's emulated FTDI adapter, vcan and can-raw. A scratch folder is shared
// read-write at the same path on both sides. Commands go to the guest agent (tests/vm/guest-agent.sh) over a
// virtio-serial port; each one's output lands in the scratch folder.
//
//   imurt::test::Vm vm;
//   ASSERT_TRUE(vm.boot({.name = "usbserial", .usb_serial = true})) << vm.why();   // once per test binary
//   imurt::test::SimProcess sim;                                                  // the host end of the adapter
//   ASSERT_TRUE(sim.start_on_socket(vm.usb_socket(), {"--rate", "100", "--duration", "0"}));
//   auto r = vm.run("modprobe ftdi_sio && imurt ports");                          // status, out, err
//
// Header-only. IMURT_VM_KERNEL, IMURT_VM_INITRAMFS and IMURT_VM_AGENT come from tests/vm/CMakeLists.txt. A missing
// qemu, kernel or initramfs is a failed boot (why() names the Debian package), never a skipped test.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process.hpp"

#if !defined(IMURT_VM_KERNEL) || !defined(IMURT_VM_INITRAMFS) || !defined(IMURT_VM_AGENT)
#error "vm.hpp needs IMURT_VM_KERNEL, IMURT_VM_INITRAMFS and IMURT_VM_AGENT (see tests/vm/CMakeLists.txt)"
#endif

namespace imurt::test {

struct VmOptions {
  std::string name = "vm";  ///< names the host work folder: <TempDir>/imurt_vm_<name>_<pid>
  bool usb_serial = false;  ///< QEMU's FTDI FT232 (usb-serial) on an xHCI controller, host end: usb_socket()
  std::string usb_serial_number = "IMURTVM01";  ///< the adapter's USB serial number string
  int memory_mb = 768;
  int boot_timeout_s = 180;  ///< TCG boots in ~8 s idle; generous for a loaded 2-core machine
};

class Vm {
 public:
  struct Run {
    int status = -1;  ///< the command's exit status; -1 if no answer came (timed_out, or the VM died)
    bool timed_out = false;
    std::string out, err;
  };

  Vm() = default;
  Vm(const Vm&) = delete;
  Vm& operator=(const Vm&) = delete;
  ~Vm() { shutdown(); }

  /// Starts qemu and waits for the agent's "ready" line. False with why() (and the console's tail) otherwise.
  bool boot(const VmOptions& o) {
    opt_ = o;
    namespace fs = std::filesystem;
    if (std::string(IMURT_VM_KERNEL).empty() || !fs::exists(IMURT_VM_KERNEL))
      return failed("no kernel for the VM (" IMURT_VM_KERNEL "): install Debian's linux-image-amd64");
    if (!fs::exists(IMURT_VM_INITRAMFS))
      return failed("no initramfs " IMURT_VM_INITRAMFS " (built by the vm_initramfs target; needs busybox-static)");
    const std::string qemu = find_program("qemu-system-x86_64");
    if (qemu.empty()) return failed("qemu-system-x86_64 not found: install Debian's qemu-system-x86");
    work_ = temp_dir() + "imurt_vm_" + o.name + "_" + std::to_string(::getpid());
    std::error_code ec;
    fs::remove_all(work_, ec);
    fs::create_directories(scratch(), ec);
    if (ec) return failed("cannot create " + scratch() + ": " + ec.message());
    const char* accel_env = std::getenv("IMURT_VM_ACCEL");
    const std::string accel = accel_env && *accel_env ? accel_env : "tcg";
    std::vector<std::string> argv = {
        qemu,
        "-accel",
        accel,
        "-cpu",
        "max",
        "-m",
        std::to_string(o.memory_mb),
        "-smp",
        "1",
        "-nographic",
        "-no-reboot",
        "-nic",
        "none",
        "-kernel",
        IMURT_VM_KERNEL,
        "-initrd",
        IMURT_VM_INITRAMFS,
        "-append",
        "console=ttyS0 quiet panic=-1 imurt.scratch=" + scratch() + " imurt.agent=" IMURT_VM_AGENT,
        "-virtfs",
        "local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap",
        "-virtfs",
        "local,path=" + scratch() + ",mount_tag=scratch,security_model=none",
        "-device",
        "virtio-serial-pci",
        "-chardev",
        "socket,id=ctl,path=" + work_ + "/ctl.sock,server=on,wait=off",
        "-device",
        "virtserialport,chardev=ctl,name=imurt.ctl"};
    if (o.usb_serial) {
      argv.insert(argv.end(),
                  {"-device", "qemu-xhci", "-chardev", "socket,id=usb0,path=" + usb_socket() + ",server=on,wait=off",
                   "-device", "usb-serial,chardev=usb0,serial=" + o.usb_serial_number});
    }
    if (!qemu_.start(argv, Stderr::kMerge)) return failed("cannot start " + qemu);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(o.boot_timeout_s);
    while (!connect_control()) {
      if (!qemu_.running()) return failed("qemu exited during start-up");
      if (std::chrono::steady_clock::now() > deadline) return failed("no control socket from qemu");
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const std::string ready = read_reply(deadline);
    if (ready.rfind("ready ", 0) != 0) return failed("the guest agent did not start (got '" + ready + "')");
    kernel_release_ = ready.substr(6);
    return true;
  }

  /// Runs `sh -c CMD` in the guest (in the host tree, as root) and waits for its end.
  Run run(const std::string& cmd, int timeout_s = 120) {
    const int id = start(cmd);
    return wait(id, timeout_s);
  }
  /// Sends CMD without waiting; wait(id) collects it. The agent runs one command at a time, in order.
  int start(const std::string& cmd) {
    const int id = ++next_id_;
    const std::string line = std::to_string(id) + " " + cmd + "\n";
    if (ctl_ < 0 || ::send(ctl_, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size()))
      return -id;
    return id;
  }
  Run wait(int id, int timeout_s) {
    Run r;
    if (id <= 0) {
      r.err = "the command could not be sent to the guest";
      return r;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    const std::string want = "done " + std::to_string(id) + " ";
    for (;;) {
      const std::string reply = read_reply(deadline);
      if (reply.empty()) {
        r.timed_out = true;
        r.err = "no answer from the guest within " + std::to_string(timeout_s) + " s; console:\n" + console_tail();
        return r;
      }
      if (reply.rfind(want, 0) == 0) {
        r.status = std::atoi(reply.c_str() + want.size());
        break;
      }
    }
    r.out = read_file(scratch() + "/" + std::to_string(id) + ".out");
    r.err = read_file(scratch() + "/" + std::to_string(id) + ".err");
    return r;
  }

  /// Ends the agent (the guest powers off) and waits for qemu; SIGKILL if it hangs.
  void shutdown() {
    if (ctl_ >= 0) {
      const std::string bye = "0 exit\n";
      (void)::send(ctl_, bye.data(), bye.size(), MSG_NOSIGNAL);
      ::close(ctl_);
      ctl_ = -1;
    }
    if (qemu_.running()) (void)qemu_.stop(0, 30000);
  }

  [[nodiscard]] const std::string& why() const noexcept { return why_; }
  [[nodiscard]] const std::string& kernel_release() const noexcept { return kernel_release_; }
  /// Host end of the emulated FTDI adapter: connect to it (imurt sim --connect) to plug the device in.
  [[nodiscard]] std::string usb_socket() const { return work_ + "/usb.sock"; }
  /// The folder both sides see at the same path, read-write.
  [[nodiscard]] std::string scratch() const { return work_ + "/scratch"; }
  /// The last bytes of the serial console (kernel messages, init errors).
  [[nodiscard]] std::string console_tail(std::size_t n = 4000) {
    (void)qemu_.running();
    const std::string& s = qemu_.out();
    return s.size() > n ? s.substr(s.size() - n) : s;
  }

  static std::string read_file(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }

 private:
  static std::string temp_dir() {
    const char* t = std::getenv("TMPDIR");
    std::string d = t && *t ? t : "/tmp";
    if (d.back() != '/') d += '/';
    return d;
  }

  bool failed(const std::string& what) {
    why_ = what;
    if (qemu_.running() || !qemu_.out().empty()) why_ += "\nconsole:\n" + console_tail();
    return false;
  }

  static std::string find_program(const std::string& name) {
    const char* path = std::getenv("PATH");
    std::stringstream ss(path ? path : "/usr/bin:/bin");
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      const std::string p = dir + "/" + name;
      if (::access(p.c_str(), X_OK) == 0) return p;
    }
    return {};
  }

  bool connect_control() {
    const std::string path = work_ + "/ctl.sock";
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) return false;
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      ::close(fd);
      return false;
    }
    ctl_ = fd;
    return true;
  }

  // One line from the agent, or "" when the deadline passes or the port closes. Keeps qemu's console pipe drained.
  std::string read_reply(std::chrono::steady_clock::time_point deadline) {
    for (;;) {
      const auto nl = inbox_.find('\n');
      if (nl != std::string::npos) {
        std::string line = inbox_.substr(0, nl);
        inbox_.erase(0, nl + 1);
        return line;
      }
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline || ctl_ < 0) return {};
      (void)qemu_.pump(0);    // keeps the console pipe drained
      (void)qemu_.running();  // reaps qemu if it died, so its console output is not lost
      pollfd p{ctl_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
      if (::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200))) <= 0) {
        (void)qemu_.pump(0);
        if (!qemu_.running()) return {};
        continue;
      }
      char buf[512];
      const ssize_t n = ::read(ctl_, buf, sizeof buf);
      if (n <= 0) return {};
      inbox_.append(buf, static_cast<std::size_t>(n));
    }
  }

  VmOptions opt_;
  Process qemu_;
  int ctl_ = -1;
  int next_id_ = 0;
  std::string work_, why_, kernel_release_, inbox_;
};

}  // namespace imurt::test
