// Standard resources (typed singletons kept in the World): the clock the scheduler
// maintains, a seeded random generator with a platform-independent sequence, and a
// small configuration store. Input arrives with the viewer; it is one more resource.
#pragma once
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "ecs/error.hpp"

namespace simhuman::ecs {

/// The clock. The scheduler writes it before each stage; systems read it.
struct Time {
  double dt = 0;                 ///< seconds this stage step covers: fixed_dt in FixedUpdate, frame_dt elsewhere
  double fixed_dt = 1.0 / 60;    ///< seconds per fixed simulation step
  double frame_dt = 0;           ///< seconds of real time the current frame covers
  double elapsed = 0;            ///< seconds of real (frame) time since the first frame
  double sim_time = 0;           ///< seconds of simulated time: fixed_tick * fixed_dt
  double alpha = 0;              ///< 0..1, how far real time is past the last fixed step (for interpolation)
  std::uint64_t frame = 0;       ///< frames started so far (0 during the first)
  std::uint64_t fixed_tick = 0;  ///< fixed steps completed so far
};

/// Deterministic random numbers (PCG32, O'Neill 2014): the same seed gives the same
/// sequence on every platform and standard library, unlike std:: distributions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0x853C49E6748FEA9Bull, std::uint64_t stream = 0xDA3E39CB94B95BDBull) {
    reseed(seed, stream);
  }
  void reseed(std::uint64_t seed, std::uint64_t stream = 0xDA3E39CB94B95BDBull) {
    state_ = 0;
    inc_ = (stream << 1u) | 1u;
    next_u32();
    state_ += seed;
    next_u32();
    has_spare_ = false;
  }
  std::uint32_t next_u32() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<std::uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  /// Uniform in [0, 1).
  double uniform() { return next_unit(); }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * next_unit(); }
  /// Uniform integer in [0, n) without modulo bias; n > 0.
  std::uint32_t below(std::uint32_t n) {
    const std::uint32_t threshold = (0u - n) % n;
    for (;;) {
      const std::uint32_t r = next_u32();
      if (r >= threshold) return r % n;
    }
  }
  /// Standard normal (Box-Muller with the cached second value).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1;
    do u1 = next_unit();
    while (u1 <= 0.0);
    const double u2 = next_unit();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(6.283185307179586 * u2);
    has_spare_ = true;
    return r * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double sd) { return mean + sd * normal(); }

 private:
  double next_unit() {
    // 53 random bits from two draws.
    const std::uint64_t hi = next_u32() >> 5, lo = next_u32() >> 6;
    return (static_cast<double>(hi) * 67108864.0 + static_cast<double>(lo)) * (1.0 / 9007199254740992.0);
  }
  std::uint64_t state_ = 0, inc_ = 1;
  double spare_ = 0;  // the second Box-Muller value, valid when has_spare_
  bool has_spare_ = false;
};

/// Named configuration values (strings, read as numbers on demand; a value that is
/// not a number is an error, not a silent fallback).
class Config {
 public:
  void set(const std::string& key, std::string value) { values_[key] = std::move(value); }
  std::optional<std::string> get(const std::string& key) const {
    auto it = values_.find(key);
    if (it == values_.end()) return std::nullopt;
    return it->second;
  }
  double number(const std::string& key, double fallback) const {
    auto v = get(key);
    if (!v) return fallback;
    std::size_t used = 0;
    double d = 0;
    try {
      d = std::stod(*v, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != v->size() || !std::isfinite(d))
      throw Error("config value '" + key + "' = '" + *v + "' is not a finite number");
    return d;
  }
  const std::map<std::string, std::string>& all() const { return values_; }

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace simhuman::ecs
