// imurt::Doorbell: lets a consumer thread sleep until a producer has pushed something, with a timeout.
// Thread context: any number of ringers (producers), normally one waiter (the consumer); all members are thread-safe.
// Cost for the producer: one atomic RMW plus one load per ring(); the futex wake syscall only happens while a waiter
// is (about to be) asleep. Linux only (futex). The epoch is 32 bits: a waiter could only miss a ring if exactly 2^32
// rings happened between its epoch() and wait_for(), and even then its timeout bounds the delay.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdint>
#include <ctime>

namespace imurt::ring {

class Doorbell {
 public:
  Doorbell() = default;
  Doorbell(const Doorbell&) = delete;
  Doorbell& operator=(const Doorbell&) = delete;

  /// Producer side, after a successful push: wakes the waiter if one sleeps. Never blocks. Real-time safe.
  void ring() noexcept {
    // seq_cst on both sides (Dekker): either the waiter sees the new epoch, or we see its registration and wake it.
    epoch_.fetch_add(1, std::memory_order_seq_cst);
    if (waiters_.load(std::memory_order_seq_cst) != 0) {
      syscall(SYS_futex, futex_word(), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
    }
  }

  /// Consumer side, step 1: read the epoch BEFORE checking the queue for data.
  [[nodiscard]] std::uint32_t epoch() const noexcept { return epoch_.load(std::memory_order_seq_cst); }

  /// Consumer side, step 2 (the queue was found empty): sleeps until ring() is called after `seen` was read, or the
  /// timeout passes. Returns true when the epoch moved (something was rung), false when the timeout passed without a
  /// ring. Stale wake-ups (a ring() that the caller already consumed) and signals are absorbed by sleeping again
  /// until the same absolute CLOCK_MONOTONIC deadline.
  bool wait_for(std::uint32_t seen, std::chrono::nanoseconds timeout) noexcept {
    waiters_.fetch_add(1, std::memory_order_seq_cst);
    bool rung = epoch_.load(std::memory_order_seq_cst) != seen;
    if (!rung && timeout.count() > 0) {
      timespec deadline{};
      clock_gettime(CLOCK_MONOTONIC, &deadline);
      const std::int64_t ns = static_cast<std::int64_t>(deadline.tv_nsec) + timeout.count();
      deadline.tv_sec += static_cast<time_t>(ns / 1'000'000'000);
      deadline.tv_nsec = static_cast<long>(ns % 1'000'000'000);
      while (!rung) {
        sleeps_.fetch_add(1, std::memory_order_relaxed);
        // The kernel compares the word to `seen` atomically with going to sleep: a ring() in between is never lost.
        // FUTEX_WAIT_BITSET takes an absolute CLOCK_MONOTONIC deadline.
        const long rc = syscall(SYS_futex, futex_word(), FUTEX_WAIT_BITSET_PRIVATE, seen, &deadline, nullptr,
                                FUTEX_BITSET_MATCH_ANY);
        rung = epoch_.load(std::memory_order_seq_cst) != seen;
        if (rc != 0 && errno == ETIMEDOUT) break;
      }
    }
    waiters_.fetch_sub(1, std::memory_order_seq_cst);
    return rung;
  }

  /// Convenience: true as soon as ready() holds, false if it still does not hold after one wait of `timeout`.
  template <class Ready>
  bool wait_until(Ready&& ready, std::chrono::nanoseconds timeout) noexcept(noexcept(ready())) {
    const std::uint32_t seen = epoch();
    if (ready()) return true;
    wait_for(seen, timeout);
    return ready();
  }

  /// Number of futex sleeps entered by wait_for() (diagnostics; relaxed).
  [[nodiscard]] std::uint64_t sleeps() const noexcept { return sleeps_.load(std::memory_order_relaxed); }

 private:
  std::uint32_t* futex_word() noexcept { return reinterpret_cast<std::uint32_t*>(&epoch_); }

  std::atomic<std::uint32_t> epoch_{0};
  std::atomic<std::uint32_t> waiters_{0};
  std::atomic<std::uint64_t> sleeps_{0};
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t) &&
                    std::atomic<std::uint32_t>::is_always_lock_free,
                "futex needs a plain 32-bit word");
};

}  // namespace imurt::ring
