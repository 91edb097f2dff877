// Dense run-time ids for component and resource types. Ids index the world's pool
// table, so they are small consecutive integers assigned on first use; they are not
// stable across processes and must never be serialised (use names for that).
#pragma once
#include <atomic>
#include <cstdint>
#include <string_view>

namespace simhuman::ecs {

using TypeId = std::uint32_t;

namespace detail {
inline std::atomic<TypeId>& type_counter() {
  static std::atomic<TypeId> counter{0};
  return counter;
}
template <typename T>
struct TypeIdHolder {
  static inline const TypeId id = type_counter().fetch_add(1, std::memory_order_relaxed);
};

// The compiler's spelling of T, for error messages and timing reports.
template <typename T>
constexpr std::string_view raw_type_name() {
  std::string_view p = __PRETTY_FUNCTION__;
  const auto start = p.find("T = ") + 4;
  const auto end = p.find_first_of(";]", start);
  return p.substr(start, end - start);
}
// Evaluated once at compile time (a plain call would search the string at run time).
template <typename T>
inline constexpr std::string_view type_name_v = raw_type_name<T>();
}  // namespace detail

/// The id of a (cv-unqualified) type; the same for T and const T.
template <typename T>
TypeId type_id() {
  return detail::TypeIdHolder<std::remove_cv_t<std::remove_reference_t<T>>>::id;
}

/// Human-readable name of T, e.g. "simhuman::Position".
template <typename T>
constexpr std::string_view type_name() {
  return detail::type_name_v<std::remove_cv_t<std::remove_reference_t<T>>>;
}

}  // namespace simhuman::ecs
