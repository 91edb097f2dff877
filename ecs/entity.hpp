// Entity handles: a 32-bit slot index plus a 32-bit generation. Destroying an
// entity bumps its slot's generation, so every copy of the old handle becomes
// detectably stale (World::alive(e) is false) even after the slot is reused.
#pragma once
#include <cstdint>
#include <functional>
#include <ostream>

namespace simhuman::ecs {

struct Entity {
  static constexpr std::uint32_t kNullIndex = 0xFFFFFFFFu;

  std::uint32_t index = kNullIndex;  ///< slot in the world's entity table
  std::uint32_t generation = 0;      ///< incremented each time the slot is freed

  constexpr bool is_null() const { return index == kNullIndex; }
  constexpr explicit operator bool() const { return !is_null(); }
  /// Packs the handle into one integer (generation in the high half), e.g. for hashing.
  constexpr std::uint64_t bits() const { return (std::uint64_t{generation} << 32) | index; }
  friend constexpr bool operator==(Entity, Entity) = default;
  friend constexpr auto operator<=>(Entity a, Entity b) { return a.bits() <=> b.bits(); }
};

inline constexpr Entity null_entity{};

inline std::ostream& operator<<(std::ostream& os, Entity e) {
  if (e.is_null()) return os << "Entity(null)";
  return os << "Entity(" << e.index << "v" << e.generation << ")";
}

}  // namespace simhuman::ecs

template <>
struct std::hash<simhuman::ecs::Entity> {
  std::size_t operator()(simhuman::ecs::Entity e) const noexcept { return std::hash<std::uint64_t>{}(e.bits()); }
};
