// A crowd person's whole state as bytes: what a rank of a distributed crowd sends
// when one of its people walks into another rank's region (migration), and what a
// checkpoint holds per person. Written from a live person (its crowd components,
// root, every joint's angles, the walker with the step under way, foot skate) and
// read back into a person spawned from the same body template, so the person walks
// on as if it had never moved: the next tick computes what it would have computed.
//
//   ByteWriter w;
//   write_person(world, entity, template_index, w);      // then destroy the entity
//   ByteReader r(w.bytes(), "migration from rank 1");
//   ecs::Entity e = read_person(other_world, r, templates);
//
// The layout is the project's own (little-endian, fixed-width fields in a fixed
// order; kPersonStateVersion names it). A reader that meets a truncated record, a
// template or joint count that does not match, or a value out of range throws
// PersonStateError naming where it was reading and what it expected.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "ecs/world.hpp"
#include "systems/crowd/population.hpp"

namespace simhuman::crowd {

/// The record layout's version: written by checkpoints, checked by their reader.
inline constexpr std::uint32_t kPersonStateVersion = 1;

struct PersonStateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Appends plain values to a byte buffer.
class ByteWriter {
 public:
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<std::uint32_t>(v.size()));
    for (const T& x : v) put(x);
  }
  void put_bytes(std::span<const std::byte> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  const std::vector<std::byte>& bytes() const { return bytes_; }
  std::vector<std::byte>& bytes() { return bytes_; }
  void clear() { bytes_.clear(); }

 private:
  std::vector<std::byte> bytes_;
};

/// Reads plain values back; every read checks what is left and throws
/// PersonStateError naming `where` and the byte offset when it runs out.
class ByteReader {
 public:
  ByteReader(std::span<const std::byte> bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}
  template <typename T>
  T get(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  /// A value whose every number must be finite and of a sane size, |x| <= 1e7 (a
  /// float, double, or glm vector or matrix of floats): NaN, infinity or a huge
  /// number (which would overflow the angle kernels' integer range reduction) is
  /// refused naming `what`.
  template <typename T>
  T get_finite(const char* what) {
    const T v = get<T>(what);
    if (!all_finite(v)) fail(std::string(what) + ": not a finite number of at most 1e7");
    return v;
  }
  template <typename T>
  std::vector<T> get_finite_vector(const char* what, std::size_t max) {
    std::vector<T> v = get_vector<T>(what, max);
    for (const T& x : v)
      if (!all_finite(x)) fail(std::string(what) + ": not a finite number of at most 1e7");
    return v;
  }
  /// A vector of at most `max` elements.
  template <typename T>
  std::vector<T> get_vector(const char* what, std::size_t max) {
    const auto n = get<std::uint32_t>(what);
    if (n > max)
      fail(std::string(what) + ": " + std::to_string(n) + " elements, expected at most " + std::to_string(max));
    need(std::size_t{n} * sizeof(T), what);
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), bytes_.data() + at_, std::size_t{n} * sizeof(T));
    at_ += std::size_t{n} * sizeof(T);
    return v;
  }
  std::span<const std::byte> take(std::size_t n, const char* what) {
    need(n, what);
    const auto s = bytes_.subspan(at_, n);
    at_ += n;
    return s;
  }
  std::size_t offset() const { return at_; }
  std::size_t left() const { return bytes_.size() - at_; }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw PersonStateError(where_ + ", byte " + std::to_string(at_) + ": " + what);
  }

 private:
  template <typename T>
  static bool all_finite(const T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      return std::isfinite(v) && std::abs(v) <= 1e7;
    } else {
      static_assert(sizeof(T) % sizeof(float) == 0, "get_finite: a float, a double, or floats");
      float f[sizeof(T) / sizeof(float)];
      std::memcpy(f, &v, sizeof(T));
      for (const float x : f)
        if (!std::isfinite(x) || std::abs(x) > 1e7f) return false;
      return true;
    }
  }
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - at_ < n)
      fail(std::string("truncated: expected ") + what + " (" + std::to_string(n) + " bytes), " +
           std::to_string(bytes_.size() - at_) + " left");
  }
  std::span<const std::byte> bytes_;
  std::size_t at_ = 0;
  std::string where_;
};

/// Writes person `e` (a crowd member spawned by spawn_people, walker or point
/// mover) of body template `body`. Throws PersonStateError for an entity that is
/// not a crowd person.
void write_person(const ecs::World& w, ecs::Entity e, std::uint16_t body, ByteWriter& out);

/// Spawns the person a record describes (its template from `templates`) and
/// restores its state, its joint transforms recomputed from the restored pose.
/// Returns the new entity.
ecs::Entity read_person(ecs::World& w, ByteReader& in, std::span<const BodyTemplate> templates);

/// A hash of person e's state (its record's bytes): equal for the same person in
/// the same state in any world, on any rank.
std::uint64_t person_state_hash(const ecs::World& w, ecs::Entity e, std::uint16_t body);

}  // namespace simhuman::crowd
