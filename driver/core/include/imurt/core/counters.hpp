// Counter sets: a struct of std::uint64_t values declared once, with a name, unit and meaning per value, published
// lock-free by the one thread that writes it and read as a snapshot from any thread.
//
// Declaring a set (the struct's header, next to the struct):
//   struct LinkCounters {                       // only std::uint64_t fields (or nested counter sets)
//     std::uint64_t frames = 0;
//     std::uint64_t max_wait_ns = 0;
//   };
//   inline constexpr auto kLinkCounters = std::to_array<imurt::Counter<LinkCounters>>({
//       {&LinkCounters::frames, "frames", "frames", "frames received"},
//       {&LinkCounters::max_wait_ns, "max_wait_ns", "ns", "longest wait", "max wait (ns)", imurt::CounterKind::kGauge},
//   });
//   constexpr const auto& counter_table(const LinkCounters*) noexcept { return kLinkCounters; }  // found by ADL
// A nested set is spliced in with nested<&Outer::member>() and join() (the session's parser counters). Every use
// (PublishedCounters, for_each_counter) static_asserts that the table declares each field of the struct exactly
// once and that names are unique snake_case: a field added to the struct without a table entry does not compile.
//
// Rule for values that are not counters: the set holds only scalar std::uint64_t values, each a kCounter (an event
// count that never decreases) or a kGauge (a level the writer sets, such as a high-water mark). State enums, arrays
// (histograms, per-consumer values) and configuration stay outside: a snapshot type that carries them derives from
// the counter struct (`struct SessionStats : SessionCounters { SessionState state; }`), so `stats.samples` reads
// the same either way, and its owner publishes the rest itself.
//
// Threads: PublishedCounters has ONE writer thread (publish(), add(), set()): relaxed loads and stores only, no
// read-modify-write, allocation, lock, syscall or exception, so it runs on the real-time and driver threads. Any
// thread may call snapshot(): each field is read whole (consistent per field, not across fields), and a counter
// never reads lower than in an earlier snapshot taken by the same thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace imurt {

enum class CounterKind : std::uint8_t {
  kCounter,  ///< events since start: never decreases; a rate is the difference of two snapshots
  kGauge,    ///< a level the writer sets (e.g. a high-water mark): compared, never differenced
};

/// What a reader needs to know about one value of a set.
struct CounterInfo {
  std::string_view name;     ///< snake_case, unique in its set, stable: the daemon's diagnostics key
  std::string_view unit;     ///< "samples", "frames", "bytes", "events", "ns", ...
  std::string_view meaning;  ///< one line
  std::string_view label;    ///< the CLI report's wording; empty: the name with '_' read as ' ' (counter_label())
  CounterKind kind = CounterKind::kCounter;
};

/// The words the CLI report prints for a value: its label, else its name with '_' as ' '. Allocates (control path).
inline std::string counter_label(const CounterInfo& info) {
  if (!info.label.empty()) return std::string(info.label);
  std::string s(info.name);
  for (char& c : s) {
    if (c == '_') c = ' ';
  }
  return s;
}

/// One entry of a set's table: its info and where the value lives in S.
template <class S>
class Counter {
 public:
  using Struct = S;
  /// Reaches a nested entry's value in s (selects the sub-struct, then the field).
  using Reach = std::uint64_t& (*)(S& s) noexcept;

  /// A field of S itself.
  constexpr Counter(std::uint64_t S::*field, std::string_view name, std::string_view unit, std::string_view meaning,
                    std::string_view label = {}, CounterKind kind = CounterKind::kCounter) noexcept
      : info_{name, unit, meaning, label, kind}, field_(field) {}
  /// An entry of a nested set (made by nested()).
  constexpr Counter(const CounterInfo& entry, Reach via) noexcept : info_(entry), reach_(via) {}

  [[nodiscard]] constexpr const CounterInfo& info() const noexcept { return info_; }
  [[nodiscard]] constexpr std::uint64_t& ref(S& s) const noexcept { return field_ != nullptr ? s.*field_ : reach_(s); }
  // The nested accessor only reads through the reference it gets for a const S.
  [[nodiscard]] constexpr std::uint64_t value(const S& s) const noexcept { return ref(const_cast<S&>(s)); }
  /// The field, for an entry of S itself; null for an entry of a nested set.
  [[nodiscard]] constexpr std::uint64_t S::*field() const noexcept { return field_; }
  /// The accessor, for an entry of a nested set; null for an entry of S itself.
  [[nodiscard]] constexpr Reach reach() const noexcept { return reach_; }

 private:
  CounterInfo info_;
  std::uint64_t S::*field_ = nullptr;
  Reach reach_ = nullptr;
};

/// Whether S has a table (a `counter_table(const S*)` found by argument-dependent lookup; a type derived from a
/// counter struct finds its base's).
template <class S>
concept CounterSet = requires {
  counter_table(static_cast<const S*>(nullptr));
};

/// The table of S: a std::array<Counter<C>, N>, C being S or the counter struct S derives from.
template <CounterSet S>
[[nodiscard]] constexpr const auto& counters_of() noexcept {
  return counter_table(static_cast<const S*>(nullptr));
}

namespace counters_detail {

template <class M>
struct MemberOf;
template <class C, class T>
struct MemberOf<T C::*> {
  using Class = C;
  using Type = T;
};

// Entry I of Table in s, resolved at compile time (the writer's path: a plain access at a fixed offset, no call).
template <const auto& Table, std::size_t I, class S>
constexpr std::uint64_t& at(S& s) noexcept {
  constexpr auto field = Table[I].field();
  if constexpr (field != nullptr) {
    return s.*field;
  } else {
    constexpr auto reach = Table[I].reach();
    return reach(s);
  }
}

// Entry I of the set in member Member.
template <auto Member, std::size_t I>
constexpr std::uint64_t& nested_at(typename MemberOf<decltype(Member)>::Class& s) noexcept {
  return at<counters_of<typename MemberOf<decltype(Member)>::Type>(), I>(s.*Member);
}

constexpr bool snake_case(std::string_view n) noexcept {
  if (n.empty() || n.front() < 'a' || n.front() > 'z' || n.back() == '_') return false;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const char c = n[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok || (c == '_' && n[i + 1] == '_')) return false;
  }
  return true;
}

}  // namespace counters_detail

/// The entries of the set held in member `Member` of Outer, as entries of Outer (its info, in its own order).
template <auto Member>
[[nodiscard]] constexpr auto nested() noexcept {
  using Outer = typename counters_detail::MemberOf<decltype(Member)>::Class;
  using Inner = typename counters_detail::MemberOf<decltype(Member)>::Type;
  constexpr const auto& inner = counters_of<Inner>();
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<Counter<Outer>, sizeof...(I)>{
        Counter<Outer>(inner[I].info(), &counters_detail::nested_at<Member, I>)...};
  }
  (std::make_index_sequence<inner.size()>{});
}

/// The parts one after the other: a table in the order its readers list it.
template <class S, std::size_t... N>
[[nodiscard]] constexpr auto join(const std::array<Counter<S>, N>&... parts) noexcept {
  constexpr std::size_t total = (N + ...);
  std::array<const Counter<S>*, total> flat{};
  std::size_t k = 0;
  (
      [&] {
        for (const Counter<S>& c : parts) flat[k++] = &c;
      }(),
      ...);
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<Counter<S>, total>{*flat[I]...};
  }
  (std::make_index_sequence<total>{});
}

/// True when the table declares every field of its struct exactly once: as many entries as the struct has
/// std::uint64_t slots, and no two entries reaching the same value.
template <class S, std::size_t N>
[[nodiscard]] consteval bool declares_every_field(const std::array<Counter<S>, N>& table) {
  if (sizeof(S) != N * sizeof(std::uint64_t)) return false;
  S probe{};
  for (std::size_t i = 0; i < N; ++i) table[i].ref(probe) = i + 1;
  for (std::size_t i = 0; i < N; ++i) {
    if (table[i].value(probe) != i + 1) return false;
  }
  return true;
}

/// True when every name is snake_case and unique in the table, and every unit and meaning is given.
template <class S, std::size_t N>
[[nodiscard]] consteval bool names_are_valid(const std::array<Counter<S>, N>& table) {
  for (std::size_t i = 0; i < N; ++i) {
    const CounterInfo& c = table[i].info();
    if (!counters_detail::snake_case(c.name) || c.unit.empty() || c.meaning.empty()) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (table[j].info().name == c.name) return false;
    }
  }
  return true;
}

/// The table of S, checked (every use of a set goes through here).
template <CounterSet S>
[[nodiscard]] constexpr const auto& checked_counters_of() noexcept {
  constexpr const auto& table = counters_of<S>();
  static_assert(declares_every_field(table),
                "the counter table must declare every std::uint64_t field of its struct exactly once");
  static_assert(names_are_valid(table), "counter names must be unique snake_case, with a unit and a meaning");
  return table;
}

/// The struct a set's table describes (S itself, or the counter struct S derives from).
template <CounterSet S>
using CounterStruct = typename std::remove_cvref_t<decltype(counters_of<S>()[0])>::Struct;

/// Readers: fn(const CounterInfo&, std::uint64_t value) for each value of the snapshot, in declaration order.
template <CounterSet S, class Fn>
constexpr void for_each_counter(const S& snapshot, Fn&& fn) {
  for (const auto& c : checked_counters_of<S>()) fn(c.info(), c.value(snapshot));
}

/// Cache-line size the published values are aligned to (a fixed value, not std::hardware_destructive_interference_size,
/// which may change with compiler flags).
inline constexpr std::size_t kCounterLine = 64;

/// A counter set shared between its one writer thread and any number of readers (see the top of this file).
template <CounterSet S>
class PublishedCounters {
  static_assert(std::is_same_v<S, CounterStruct<S>>, "publish the counter struct itself, not a type derived from it");
  static constexpr const auto& kTable = checked_counters_of<S>();
  static constexpr std::size_t kSize = kTable.size();
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free);

 public:
  /// Writer: every value of s (relaxed stores).
  void publish(const S& s) noexcept {
    // at() only reads through the reference here.
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (values_[I].store(counters_detail::at<kTable, I>(const_cast<S&>(s)), std::memory_order_relaxed), ...);
    }
    (std::make_index_sequence<kSize>{});
  }

  /// Writer, for a writer that keeps no copy of its own: value += n (load + store, no read-modify-write).
  template <auto Field>
  void add(std::uint64_t n = 1) noexcept {
    std::atomic<std::uint64_t>& v = values_[kIndex<Field>];
    v.store(v.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }
  /// Writer: value = v.
  template <auto Field>
  void set(std::uint64_t v) noexcept {
    values_[kIndex<Field>].store(v, std::memory_order_relaxed);
  }
  /// Any thread: one value.
  template <auto Field>
  [[nodiscard]] std::uint64_t get() const noexcept {
    return values_[kIndex<Field>].load(std::memory_order_relaxed);
  }

  /// Any thread: every value, each read whole.
  [[nodiscard]] S snapshot() const noexcept {
    S s{};
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((counters_detail::at<kTable, I>(s) = values_[I].load(std::memory_order_relaxed)), ...);
    }
    (std::make_index_sequence<kSize>{});
    return s;
  }

 private:
  // The entry of a field of S itself (add/set/get name fields of the struct, not of a nested set).
  template <auto Field>
  static consteval std::size_t index_of() {
    static_assert(std::is_same_v<decltype(Field), std::uint64_t S::*>, "a std::uint64_t field of the counter struct");
    std::size_t i = 0;
    while (i < kSize && kTable[i].field() != Field) ++i;
    return i;
  }
  template <auto Field>
  static constexpr std::size_t kIndex = [] {
    constexpr std::size_t i = index_of<Field>();
    static_assert(i < kSize, "the field has no entry of its own in the table");
    return i;
  }();

  // Own cache lines: the writer's stores do not invalidate a neighbour's data.
  alignas(kCounterLine) std::array<std::atomic<std::uint64_t>, kSize> values_{};
};

}  // namespace imurt
