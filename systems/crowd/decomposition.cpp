// Recursive coordinate bisection (see decomposition.hpp).
#include "systems/crowd/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace simhuman::crowd {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

void cut(std::span<const glm::vec2> points, std::vector<std::uint32_t>& idx, std::size_t begin, std::size_t end,
         Region box, int parts, int first, std::vector<Region>& out) {
  if (parts == 1) {
    out[static_cast<std::size_t>(first)] = box;
    return;
  }
  const int left = parts / 2;
  // The longer side of the people's own bounds (of the box when it holds nobody).
  glm::vec2 lo(kInf), hi(-kInf);
  for (std::size_t k = begin; k < end; ++k) {
    lo = glm::min(lo, points[idx[k]]);
    hi = glm::max(hi, points[idx[k]]);
  }
  if (begin == end) {
    lo = glm::vec2(std::isfinite(box.lo.x) ? box.lo.x : -1.0f, std::isfinite(box.lo.y) ? box.lo.y : -1.0f);
    hi = glm::vec2(std::isfinite(box.hi.x) ? box.hi.x : lo.x + 2.0f, std::isfinite(box.hi.y) ? box.hi.y : lo.y + 2.0f);
  }
  const int axis = hi.x - lo.x >= hi.y - lo.y ? 0 : 1;
  const std::size_t n = end - begin;
  const std::size_t k = n * static_cast<std::size_t>(left) / static_cast<std::size_t>(parts);
  float at;
  if (n == 0) {
    at = 0.5f * (lo[axis] + hi[axis]);
  } else {
    auto by = [&](std::uint32_t a, std::uint32_t b) {
      return points[a][axis] < points[b][axis] || (points[a][axis] == points[b][axis] && a < b);
    };
    std::sort(idx.begin() + static_cast<std::ptrdiff_t>(begin), idx.begin() + static_cast<std::ptrdiff_t>(end), by);
    if (k == 0)
      at = points[idx[begin]][axis] - 0.5f;
    else if (k == n)
      at = points[idx[end - 1]][axis] + 0.5f;
    else
      at = 0.5f * (points[idx[begin + k - 1]][axis] + points[idx[begin + k]][axis]);
    // Half-open regions: the cut must leave the first k people below it.
    while (k > 0 && k < n && !(points[idx[begin + k - 1]][axis] < at)) at = std::nextafter(at, kInf);
  }
  Region a = box, b = box;
  a.hi[axis] = at;
  b.lo[axis] = at;
  std::size_t mid = begin;
  while (mid < end && points[idx[mid]][axis] < at) ++mid;
  cut(points, idx, begin, mid, a, left, first, out);
  cut(points, idx, mid, end, b, parts - left, first + left, out);
}

}  // namespace

Decomposition::Decomposition() : regions_{Region{glm::vec2(-kInf), glm::vec2(kInf)}} {}

Decomposition Decomposition::bisect(std::span<const glm::vec2> points, int parts) {
  if (parts < 1 || parts > 65536)
    throw std::invalid_argument("Decomposition::bisect: expected 1..65536 parts, got " + std::to_string(parts));
  std::vector<std::uint32_t> idx;
  idx.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (std::isfinite(points[i].x) && std::isfinite(points[i].y)) idx.push_back(static_cast<std::uint32_t>(i));
  Decomposition d;
  d.regions_.assign(static_cast<std::size_t>(parts), Region{});
  cut(points, idx, 0, idx.size(), Region{glm::vec2(-kInf), glm::vec2(kInf)}, parts, 0, d.regions_);
  return d;
}

Decomposition Decomposition::from_regions(std::vector<Region> regions) {
  if (regions.empty()) throw std::invalid_argument("Decomposition: expected at least one region, got none");
  Decomposition d;
  d.regions_ = std::move(regions);
  // Probe the cuts' neighbourhoods and far away: each point in exactly one region.
  std::vector<float> xs{-1e30f, 1e30f}, zs{-1e30f, 1e30f};
  for (const Region& r : d.regions_)
    for (const float f : {r.lo.x, r.hi.x})
      if (std::isfinite(f)) xs.insert(xs.end(), {f, std::nextafter(f, -kInf)});
  for (const Region& r : d.regions_)
    for (const float f : {r.lo.y, r.hi.y})
      if (std::isfinite(f)) zs.insert(zs.end(), {f, std::nextafter(f, -kInf)});
  if (xs.size() * zs.size() <= 1u << 20)
    for (const float x : xs)
      for (const float z : zs) {
        int n = 0;
        for (const Region& r : d.regions_) n += r.contains({x, z}) ? 1 : 0;
        if (n != 1)
          throw std::invalid_argument("Decomposition: the regions do not tile the plane: (" + std::to_string(x) + ", " +
                                      std::to_string(z) + ") is in " + std::to_string(n) + " of them");
      }
  return d;
}

int Decomposition::owner(glm::vec2 p) const {
  for (std::size_t r = 0; r < regions_.size(); ++r)
    if (regions_[r].contains(p)) return static_cast<int>(r);
  return 0;  // NaN
}

float Decomposition::distance(int r, glm::vec2 p) const {
  const Region& g = regions_.at(static_cast<std::size_t>(r));
  const float dx = std::max({g.lo.x - p.x, 0.0f, p.x - g.hi.x});
  const float dz = std::max({g.lo.y - p.y, 0.0f, p.y - g.hi.y});
  return std::sqrt(dx * dx + dz * dz);
}

double imbalance(std::span<const std::uint64_t> people) {
  if (people.empty()) return 0.0;
  const double total = static_cast<double>(std::accumulate(people.begin(), people.end(), std::uint64_t{0}));
  if (total <= 0) return 0.0;
  const double most = static_cast<double>(*std::max_element(people.begin(), people.end()));
  return most / (total / static_cast<double>(people.size()));
}

}  // namespace simhuman::crowd
