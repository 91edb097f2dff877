// The distributed crowd's reductions over any Comm (see comm.hpp).
#include "systems/crowd/comm.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace simhuman::crowd {

namespace {

// Every process's values, element by element, folded with f.
template <typename T, typename F>
void reduce(Comm& c, std::span<T> v, const char* what, F f) {
  const std::vector<Bytes> all = c.all_gather(std::as_bytes(v), what);
  std::vector<T> acc(v.begin(), v.end());
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (static_cast<int>(r) == c.rank()) continue;
    const Bytes& b = all[r];
    if (b.size() != v.size_bytes())
      throw CommError(std::string(what) + ": process " + std::to_string(r) + " gave " + std::to_string(b.size()) +
                      " bytes, this one " + std::to_string(v.size_bytes()));
    for (std::size_t i = 0; i < v.size(); ++i) {
      T x;
      std::memcpy(&x, b.data() + i * sizeof x, sizeof x);
      acc[i] = f(acc[i], x);
    }
  }
  std::copy(acc.begin(), acc.end(), v.begin());
}

}  // namespace

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

void Comm::sum(std::span<std::uint64_t> v, const char* what) {
  reduce(*this, v, what, [](std::uint64_t a, std::uint64_t b) { return a + b; });
}

void Comm::max(std::span<double> v, const char* what) {
  reduce(*this, v, what, [](double a, double b) { return std::max(a, b); });
}

}  // namespace simhuman::crowd
