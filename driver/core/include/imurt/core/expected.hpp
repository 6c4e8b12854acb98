// The project's one convention for fallible calls outside the real-time path (docs/architecture.md, "Errors"):
// a function that can fail returns Expected<T> (Status for no value), holding either the value or an Error whose
// message is complete and names what failed: the file, line and field, the flag, or the port, and what was
// expected. Callers print error().message as it is (the CLI prefixes the command name).
// The real-time path does not use this: it returns values and counts faults (counters.hpp).
// A minimal std::expected (C++23) that also builds with clang 14 in C++20; no exceptions are thrown by it.
#pragma once

#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace imurt {

/// Why a call failed. message is one line, no trailing newline, e.g.
/// "cal.yaml:12:5: accelerometer.K: expected 3 positive numbers, got 2".
struct Error {
  std::string message;
  int code = 0;  ///< errno (or the subsystem's code) when the failure came from the OS; 0 otherwise
};

/// Wraps an Error on its way into an Expected (as std::unexpected does).
struct Unexpected {
  Error error;
};

/// The error return of a fallible function: `return fail("file.csv:3: expected 7 columns");`.
inline Unexpected fail(std::string message, int code = 0) {
  return Unexpected{Error{std::move(message), code}};
}
inline Unexpected fail(Error error) {
  return Unexpected{std::move(error)};
}

template <class T>
class [[nodiscard]] Expected {
  static_assert(!std::is_reference_v<T> && !std::is_same_v<std::remove_cv_t<T>, Error>);

  template <class U>
  static constexpr bool kAcceptsValue =
      std::is_constructible_v<T, U&&> && !std::is_same_v<std::remove_cvref_t<U>, Expected> &&
      !std::is_same_v<std::remove_cvref_t<U>, Unexpected>;

 public:
  using value_type = T;

  /// A default-constructed value (only where T has one: the constructor is instantiated on use only).
  Expected() : v_(std::in_place_index<0>) {}
  // Any value T can be built from; Expected and Unexpected themselves are kept out, so this never hides the copy
  // and move constructors.
  template <class U = T, std::enable_if_t<kAcceptsValue<U>, int> = 0>
  Expected(U&& value)  // NOLINT(google-explicit-constructor,bugprone-forwarding-reference-overload)
      : v_(std::in_place_index<0>, std::forward<U>(value)) {}
  Expected(Unexpected u) : v_(std::in_place_index<1>, std::move(u.error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool has_value() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }

  /// The value; only when has_value() (checked in debug builds by std::get).
  T& value() & { return *std::get_if<0>(&v_); }
  const T& value() const& { return *std::get_if<0>(&v_); }
  T&& value() && { return std::move(*std::get_if<0>(&v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  /// The error; only when !has_value().
  [[nodiscard]] const Error& error() const& { return *std::get_if<1>(&v_); }
  [[nodiscard]] Error&& error() && { return std::move(*std::get_if<1>(&v_)); }

  template <class U>
  [[nodiscard]] T value_or(U&& fallback) const& {
    return has_value() ? value() : static_cast<T>(std::forward<U>(fallback));
  }

 private:
  std::variant<T, Error> v_;
};

/// Expected<void>: success or an Error.
template <>
class [[nodiscard]] Expected<void> {
 public:
  using value_type = void;
  Expected() = default;
  Expected(Unexpected u) : error_(std::move(u.error)), failed_(true) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool has_value() const noexcept { return !failed_; }
  explicit operator bool() const noexcept { return has_value(); }
  [[nodiscard]] const Error& error() const& { return error_; }
  [[nodiscard]] Error&& error() && { return std::move(error_); }

 private:
  Error error_;
  bool failed_ = false;
};

/// A call that returns no value: `Status save(...)`; `return {};` on success.
using Status = Expected<void>;

}  // namespace imurt
