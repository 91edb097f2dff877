// Cutting a floor plan into one region per process of a distributed crowd:
// recursive coordinate bisection of the people's positions. Each cut splits the
// people of a box along its longer side at the share of the processes on either
// side, half-way between the two people nearest the cut, so every region holds
// about the same number of people and the regions tile the plane (the outermost
// reach to infinity: nobody is ever outside every region).
//
//   Decomposition d = Decomposition::bisect(positions, 4);
//   int rank = d.owner({x, z});          // whose person this is
//   float gap = d.distance(rank, {x, z}); // 0 inside; a ghost goes where gap < halo
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/common.hpp>
#include <glm/vec2.hpp>

namespace simhuman::crowd {

/// One process's region: the floor points p with lo <= p < hi (x, then z), m.
struct Region {
  glm::vec2 lo{0.0f}, hi{0.0f};
  bool contains(glm::vec2 p) const { return p.x >= lo.x && p.x < hi.x && p.y >= lo.y && p.y < hi.y; }
};

class Decomposition {
 public:
  /// The whole plane as one region.
  Decomposition();
  /// Recursive coordinate bisection of `points` into `parts` regions (parts >= 1;
  /// throws std::invalid_argument otherwise). Deterministic: the same points give
  /// the same regions on every process (ties in a coordinate broken by index).
  static Decomposition bisect(std::span<const glm::vec2> points, int parts);
  /// Regions as given (a checkpoint's); throws std::invalid_argument unless they
  /// tile the plane (each of a grid of probe points in exactly one).
  static Decomposition from_regions(std::vector<Region> regions);

  int size() const { return static_cast<int>(regions_.size()); }
  const std::vector<Region>& regions() const { return regions_; }
  /// The region containing p (exactly one does; NaN coordinates go to region 0).
  int owner(glm::vec2 p) const;
  /// How far p is from region r, m (0 inside it).
  float distance(int r, glm::vec2 p) const;

 private:
  std::vector<Region> regions_;
};

/// The most people on one process over the mean (1: perfectly even; 0 for nobody).
double imbalance(std::span<const std::uint64_t> people_per_rank);

}  // namespace simhuman::crowd
