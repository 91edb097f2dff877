// A small, fast 64-bit hasher for world-state fingerprints (World::hash). It is
// deterministic across runs and thread counts; it is not cryptographic.
//
// Customisation: a component type is hashed with hash_append(Hasher&, const T&),
// found by argument-dependent lookup. Without one, trivially copyable types are
// hashed by their bytes with padding cleared (__builtin_clear_padding), so two
// equal values hash equally. Compilers without that builtin (clang before 15)
// hash the padding bytes too: there, give a type with padding a hash_append.
#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <type_traits>

namespace simhuman::ecs {

class Hasher {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (n >= 8) {
      std::uint64_t w;
      std::memcpy(&w, p, 8);
      mix(w);
      p += 8;
      n -= 8;
    }
    if (n) {
      std::uint64_t w = 0;
      std::memcpy(&w, p, n);
      mix(w ^ (std::uint64_t{n} << 56));
    }
  }
  void u64(std::uint64_t v) { mix(v); }
  void str(std::string_view s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  std::uint64_t value() const {
    // Final avalanche (splitmix64 finaliser).
    std::uint64_t z = state_ + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  void mix(std::uint64_t w) {
    w *= 0x87C37B91114253D5ull;
    w = std::rotl(w, 31);
    w *= 0x4CF5AD432745937Full;
    state_ ^= w;
    state_ = std::rotl(state_, 27) * 5 + 0x52DCE729;
  }
  std::uint64_t state_ = 0x6A09E667F3BCC909ull;
};

/// True when padding bytes are cleared before hashing (see above).
#if defined(__has_builtin)
#if __has_builtin(__builtin_clear_padding)
inline constexpr bool kHashClearsPadding = true;
#else
inline constexpr bool kHashClearsPadding = false;
#endif
#else
inline constexpr bool kHashClearsPadding = false;
#endif

namespace detail {
template <typename T>
concept HasHashAppend = requires(Hasher& h, const T& v) {
  hash_append(h, v);
};

template <typename T>
void hash_value_into(Hasher& h, const T& v) {
  if constexpr (HasHashAppend<T>) {
    hash_append(h, v);
  } else {
    static_assert(std::is_trivially_copyable_v<T>,
                  "World::hash needs hash_append(Hasher&, const T&) for non-trivially-copyable T");
    alignas(T) unsigned char buf[sizeof(T)];
    std::memcpy(buf, &v, sizeof(T));
#if defined(__has_builtin)
#if __has_builtin(__builtin_clear_padding)
    __builtin_clear_padding(reinterpret_cast<T*>(buf));
#endif
#endif
    h.bytes(buf, sizeof(T));
  }
}
}  // namespace detail

}  // namespace simhuman::ecs
