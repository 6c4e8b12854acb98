// Name tables for enums: one table per enum serves both printing and parsing, so the two cannot disagree.
// No allocation, no exceptions: usable on the real-time path.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <utility>

namespace imurt {

template <typename E, std::size_t N>
using EnumNames = std::array<std::pair<E, const char*>, N>;

/// The table's name for `value`, or "?" for a value the table does not list.
template <typename E, std::size_t N>
[[nodiscard]] constexpr const char* enum_name(E value, const EnumNames<E, N>& table) noexcept {
  for (const auto& [v, name] : table)
    if (v == value) return name;
  return "?";
}

/// The first value whose name is exactly `text`; nullopt when none is.
template <typename E, std::size_t N>
[[nodiscard]] constexpr std::optional<E> parse_enum(std::string_view text, const EnumNames<E, N>& table) noexcept {
  for (const auto& [v, name] : table)
    if (text == name) return v;
  return std::nullopt;
}

}  // namespace imurt
