// Heap allocation counter for the "no allocation after start-up" tests (docs/realtime.md).
//
// What is counted: every replaceable global operator new / delete variant, and the malloc family:
//  - release builds: malloc, calloc, realloc, reallocarray, free, aligned_alloc, posix_memalign, memalign, valloc and
//    pvalloc are defined (interposed) and forward to glibc's __libc_* entry points;
//  - ASan/TSan builds: the sanitizer owns malloc (defining it would bypass its allocator), so the sanitizer's own hook,
//    __sanitizer_install_malloc_and_free_hooks, reports every malloc/free instead. Same check, no skip. (operator new
//    calls malloc, so there an armed `new` counts twice: fine for "must be zero", controls use >=.)
// A call is counted while the calling thread is armed (CountOnThisThread, or arm_this_thread() from a thread's own
// start hook) or while counting is armed for every thread (CountOnAllThreads, for threads the test cannot hook).
//
// THE RULE: the interposed definitions must exist exactly once per test executable. In exactly ONE source file of
// each executable that uses the counter, write
//     #define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
//     #include "alloc_counter.hpp"
// Other source files of the same executable include the header without the macro (they share the counting state:
// inline variables). Two definitions give a duplicate-symbol link error; none gives a counter that never counts,
// which the positive control of each test (allocations made on purpose are seen) catches.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace imurt::test::alloc {

// Static TLS (initial-exec) and constant-initialised: reading it from inside malloc never allocates or recurses.
[[gnu::tls_model("initial-exec")]] inline thread_local bool t_armed = false;
inline std::atomic<bool> g_all_armed{false};
inline std::atomic<std::uint64_t> g_allocs{0};  // allocations (malloc family, operator new) while armed
inline std::atomic<std::uint64_t> g_frees{0};   // frees (free, operator delete) of non-null pointers while armed

inline bool armed() noexcept {
  return t_armed || g_all_armed.load(std::memory_order_relaxed);
}
inline void note_alloc() noexcept {
  if (armed()) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
inline void note_free(const void* p) noexcept {
  if (p != nullptr && armed()) g_frees.fetch_add(1, std::memory_order_relaxed);
}

struct Counts {
  std::uint64_t allocs = 0, frees = 0;
};
inline Counts snapshot() noexcept {
  return {g_allocs.load(), g_frees.load()};
}
inline Counts operator-(const Counts& a, const Counts& b) noexcept {
  return {a.allocs - b.allocs, a.frees - b.frees};
}

/// For thread start/exit hooks with a C signature (e.g. RtLoopConfig::on_loop_enter / on_loop_exit).
inline void arm_this_thread(void* = nullptr) noexcept {
  t_armed = true;
}
inline void disarm_this_thread(void* = nullptr) noexcept {
  t_armed = false;
}

/// Counts this thread's allocations for the scope's lifetime.
class CountOnThisThread {
 public:
  CountOnThisThread() noexcept : was_(t_armed) { t_armed = true; }
  ~CountOnThisThread() { t_armed = was_; }
  CountOnThisThread(const CountOnThisThread&) = delete;
  CountOnThisThread& operator=(const CountOnThisThread&) = delete;

 private:
  bool was_;
};

/// Counts every thread's allocations for the scope's lifetime (the process must be otherwise quiet).
class CountOnAllThreads {
 public:
  CountOnAllThreads() noexcept { g_all_armed.store(true); }
  ~CountOnAllThreads() { g_all_armed.store(false); }
  CountOnAllThreads(const CountOnAllThreads&) = delete;
  CountOnAllThreads& operator=(const CountOnAllThreads&) = delete;
};

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kViaSanitizerHooks = true;
#else
inline constexpr bool kViaSanitizerHooks = false;
#endif

/// Sanitizer builds: whether the malloc hooks were installed (defined with the operators). Release: true.
bool hooks_installed() noexcept;

}  // namespace imurt::test::alloc

#ifdef IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <new>

namespace imurt::test::alloc::detail {
inline void* checked(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
// Out of line so that the compiler does not inline free() into callers of delete and warn about new/free pairing
// (-Wmismatched-new-delete), which is what replacing them means.
[[gnu::noinline]] inline void release(void* p) noexcept {
  note_free(p);
  std::free(p);
}
inline void* aligned(std::size_t n, std::align_val_t a) noexcept {
  void* p = nullptr;
  const std::size_t al = std::max(static_cast<std::size_t>(a), sizeof(void*));
  return posix_memalign(&p, al, n ? n : 1) == 0 ? p : nullptr;
}
}  // namespace imurt::test::alloc::detail

// ---- global operator new / delete: every replaceable variant ----
void* operator new(std::size_t n) {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::checked(std::malloc(n ? n : 1));
}
void* operator new[](std::size_t n) {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::checked(std::malloc(n ? n : 1));
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  imurt::test::alloc::note_alloc();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  imurt::test::alloc::note_alloc();
  return std::malloc(n ? n : 1);
}
void* operator new(std::size_t n, std::align_val_t a) {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::checked(imurt::test::alloc::detail::aligned(n, a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::checked(imurt::test::alloc::detail::aligned(n, a));
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::aligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  imurt::test::alloc::note_alloc();
  return imurt::test::alloc::detail::aligned(n, a);
}
void operator delete(void* p) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  imurt::test::alloc::detail::release(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  imurt::test::alloc::detail::release(p);
}

// ---- malloc family (noexcept: glibc declares them __THROW) ----
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace imurt::test::alloc::detail {
inline void sanitizer_malloc_hook(const volatile void*, std::size_t) {
  note_alloc();
}
inline void sanitizer_free_hook(const volatile void* p) {
  note_free(const_cast<const void*>(p));
}
inline const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(sanitizer_malloc_hook, sanitizer_free_hook);
}  // namespace imurt::test::alloc::detail
bool imurt::test::alloc::hooks_installed() noexcept {
  return detail::g_hooks_installed == 1;
}
#else
bool imurt::test::alloc::hooks_installed() noexcept {
  return true;
}
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);

void* malloc(std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_realloc(p, n);
}
void* reallocarray(void* p, std::size_t n, std::size_t m) noexcept {
  imurt::test::alloc::note_alloc();
  if (m != 0 && n > static_cast<std::size_t>(-1) / m) {
    errno = ENOMEM;
    return nullptr;
  }
  return __libc_realloc(p, n * m);
}
void free(void* p) noexcept {
  imurt::test::alloc::note_free(p);
  __libc_free(p);
}
void* aligned_alloc(std::size_t al, std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_memalign(al, n);
}
void* memalign(std::size_t al, std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  if (al < sizeof(void*) || (al & (al - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(al, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_valloc(n);
}
void* pvalloc(std::size_t n) noexcept {
  imurt::test::alloc::note_alloc();
  return __libc_pvalloc(n);
}
}  // extern "C"
#endif
#endif  // IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
