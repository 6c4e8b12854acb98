// imurt::SpscRing<T>: bounded, lock-free, single-producer single-consumer ring for trivially copyable T
// (the project's imurt::ImuSample, 64 bytes).
//
// Thread context: exactly ONE producer thread calls try_push(); exactly ONE consumer thread calls try_pop();
// capacity(), size_approx(), dropped(), pushed(), popped() may be called from any thread.
// The producer never blocks: a push into a full ring fails, returns false and counts one drop.
// Capacity: fixed at construction, ROUNDED UP to the next power of two (0 and absurd sizes are rejected with
// std::invalid_argument); every slot is usable (indices are free-running 64-bit counters, index = count & mask).
// Memory: allocated once in the constructor, cache-line aligned, every page written (prefaulted) so that the first
// pushes take no page faults; optionally mlock()ed. Construction may throw; push/pop never allocate or throw.
// To sleep while the ring is empty, pair it with an imurt::Doorbell (doorbell.hpp): producer rings after a push.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "imurt/ring/doorbell.hpp"

namespace imurt::ring {

/// Cache-line size used to keep the producer's and the consumer's indices apart. A constant rather than
/// std::hardware_destructive_interference_size, whose value may change with compiler flags (ABI).
inline constexpr std::size_t kCacheLine = 64;

enum class RingMemory {
  kPrefault,         ///< touch every page at construction (default)
  kPrefaultAndLock,  ///< also mlock() the slots; failure (RLIMIT_MEMLOCK) is reported by memory_locked(), not thrown
};

template <class T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>,
                "SpscRing copies elements with plain stores: T must be trivially copyable");
  static_assert(std::is_default_constructible_v<T>, "slots are default-constructed at construction");

 public:
  using value_type = T;
  /// Largest accepted capacity (slots), far beyond any sane use; guards against size_t overflow.
  static constexpr std::size_t kMaxCapacity = std::size_t{1} << 32;

  /// Requested capacity is rounded up to the next power of two (>= 1). Throws std::invalid_argument when it is 0 or
  /// above kMaxCapacity, std::bad_alloc when memory is short.
  explicit SpscRing(std::size_t requested_capacity, RingMemory memory = RingMemory::kPrefault)
      : capacity_(round_up_capacity(requested_capacity)), mask_(capacity_ - 1), bytes_(capacity_ * sizeof(T)) {
    static_assert(std::is_standard_layout_v<SpscRing>, "layout asserts need standard layout");
    static_assert(offsetof(SpscRing, head_) % kCacheLine == 0, "producer index starts a cache line");
    static_assert(offsetof(SpscRing, tail_) % kCacheLine == 0, "consumer index starts a cache line");
    static_assert(offsetof(SpscRing, tail_) - offsetof(SpscRing, head_) >= kCacheLine,
                  "producer and consumer indices on separate cache lines");
    static_assert(offsetof(SpscRing, head_) - offsetof(SpscRing, slots_) >= kCacheLine,
                  "read-mostly fields do not share the producer's line");
    static_assert(sizeof(SpscRing) - offsetof(SpscRing, tail_) >= kCacheLine, "consumer line padded to the end");
    static_assert(std::atomic<std::uint64_t>::is_always_lock_free);

    void* raw = ::operator new (bytes_, std::align_val_t{kSlotAlign});
    std::memset(raw, 0, bytes_);
    prefault(static_cast<unsigned char*>(raw), bytes_);
    slots_ = static_cast<T*>(raw);
    for (std::size_t i = 0; i < capacity_; ++i) ::new (static_cast<void*>(slots_ + i)) T();
    if (memory == RingMemory::kPrefaultAndLock) locked_ = ::mlock(raw, bytes_) == 0;
  }

  ~SpscRing() {
    if (locked_) ::munlock(slots_, bytes_);
    // T is trivially copyable, hence trivially destructible: no per-slot destructor to run.
    ::operator delete (static_cast<void*>(slots_), std::align_val_t{kSlotAlign});
  }

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  /// Producer thread only. Copies v into the ring; false (and one more drop counted) when the ring is full.
  [[nodiscard]] bool try_push(const T& v) noexcept {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_cache_ >= capacity_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (h - tail_cache_ >= capacity_) {
        // Only the producer writes dropped_: a plain load+store avoids a locked RMW on the hot path.
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[h & mask_] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }

  /// Consumer thread only. Moves the oldest element into out; false when the ring is empty (out untouched).
  [[nodiscard]] bool try_pop(T& out) noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (t == head_cache_) return false;
    }
    out = slots_[t & mask_];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

  /// Consumer thread only: true when nothing is ready to pop (refreshes the cached producer index).
  [[nodiscard]] bool empty() noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t != head_cache_) return false;
    head_cache_ = head_.load(std::memory_order_acquire);
    return t == head_cache_;
  }

  /// Any thread: elements in the ring at some recent instant, in [0, capacity()].
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_acquire);  // tail first: head read later is >= it
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    return static_cast<std::size_t>(std::min<std::uint64_t>(h - t, capacity_));
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// Any thread: pushes that failed because the ring was full.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// Any thread: successful pushes / pops so far.
  [[nodiscard]] std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t popped() const noexcept { return tail_.load(std::memory_order_relaxed); }
  /// True when the slots were mlock()ed (RingMemory::kPrefaultAndLock and the rlimit allowed it).
  [[nodiscard]] bool memory_locked() const noexcept { return locked_; }
  /// Bytes of slot storage.
  [[nodiscard]] std::size_t memory_bytes() const noexcept { return bytes_; }

  /// The capacity a request turns into (next power of two); throws std::invalid_argument when out of range.
  static std::size_t round_up_capacity(std::size_t requested) {
    if (requested == 0 || requested > kMaxCapacity) {
      throw std::invalid_argument("SpscRing: capacity " + std::to_string(requested) + " out of range, expected 1.." +
                                  std::to_string(kMaxCapacity));
    }
    std::size_t c = 1;
    while (c < requested) c <<= 1;
    if (c > std::size_t(-1) / sizeof(T)) throw std::invalid_argument("SpscRing: capacity * sizeof(T) overflows");
    return c;
  }

 private:
  static constexpr std::size_t kSlotAlign = std::max(alignof(T), kCacheLine);

  static void prefault(unsigned char* p, std::size_t n) noexcept {
    const long page_l = ::sysconf(_SC_PAGESIZE);
    const std::size_t page = page_l > 0 ? static_cast<std::size_t>(page_l) : 4096;
    // Volatile stores so the compiler cannot drop the writes that make the kernel map every page now.
    volatile unsigned char* vp = p;
    for (std::size_t i = 0; i < n; i += page) vp[i] = 0;
    if (n) vp[n - 1] = 0;
  }

  // Read-mostly, shared by both sides (written only in the constructor).
  T* slots_ = nullptr;
  std::size_t capacity_;
  std::uint64_t mask_;
  std::size_t bytes_;
  bool locked_ = false;

  // Producer's cache line.
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  ///< next slot to write; = successful pushes
  std::uint64_t tail_cache_ = 0;                            ///< producer's last view of tail_
  std::atomic<std::uint64_t> dropped_{0};                   ///< written by the producer only

  // Consumer's cache line.
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};  ///< next slot to read; = successful pops
  std::uint64_t head_cache_ = 0;                            ///< consumer's last view of head_
  char pad_[kCacheLine - 2 * sizeof(std::uint64_t)] = {};   ///< keeps neighbours of the ring off this line
};

}  // namespace imurt::ring
