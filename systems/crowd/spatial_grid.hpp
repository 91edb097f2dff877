// Spatial indexes for crowd avoidance (systems/crowd/orca.hpp): SpatialGrid buckets
// the agents' positions every step so each agent finds its neighbours without
// looking at everyone, and ObstacleSet holds the floor plan's blocking edges, built
// once, so each agent fetches only the edges near it. Both are plain data over
// floor coordinates (metres, FloorPlan's convention); neither knows about entities.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "components/floor_plan.hpp"

namespace simhuman::crowd {

namespace detail {
/// The cell of coordinate f (in cells from a grid's origin) among n, clamped to
/// the grid (NaN: cell 0).
inline int grid_cell(float f, int n) {
  return f > 0 ? (f < static_cast<float>(n - 1) ? static_cast<int>(f) : n - 1) : 0;
}
}  // namespace detail

/// One neighbour found by SpatialGrid::nearest: its index and squared distance (m²).
struct GridNeighbour {
  float distance_sq = 0;
  std::uint32_t index = 0;
};

/// A uniform grid over a set of points, rebuilt each step from their positions.
///
/// Built by a counting sort into cells, O(n): the points are stored cell by cell
/// (cells row-major, points in a cell by ascending index), so the cells of one grid
/// row are contiguous in memory and a query reads a few contiguous runs. Rebuilding
/// reuses the buffers: once they have grown to the crowd's size, build allocates
/// nothing. Positions must be finite.
class SpatialGrid {
 public:
  SpatialGrid() = default;
  SpatialGrid(std::span<const glm::vec2> positions, float cell_size) { build(positions, cell_size); }

  /// Rebuilds the grid over `positions` with square cells of `cell_size` m (the
  /// cell is enlarged where needed to keep the number of cells near the number of
  /// points, so a sparse crowd over a large floor does not cost a huge grid).
  void build(std::span<const glm::vec2> positions, float cell_size) {
    build(
        positions.size(), [positions](std::size_t i) { return positions[i]; }, cell_size);
  }
  /// The same from any source: position(i) gives point i's position, i in [0, n)
  /// (so a caller with an array of structures builds without copying positions out).
  template <class PositionOf>
  void build(std::size_t n, PositionOf&& position, float cell_size);

  std::size_t size() const { return index_.size(); }
  float cell_size() const { return cell_; }

  /// Calls f(index, distance_sq) for every point strictly within `radius` m of p,
  /// in a fixed order (grid rows from low y, cells from low x, then ascending
  /// index): the same points give the same sequence on any thread.
  template <class F>
  void for_each_near(glm::vec2 p, float radius, F&& f) const;

  /// The most `nearest` returns.
  static constexpr std::size_t max_nearest = 64;

  /// The k points nearest to p strictly within `radius` m, excluding the point with
  /// index `exclude` (pass size() or more to exclude none), written to out[0..m)
  /// sorted by distance, ties by ascending index; returns m ≤ min(k, out.size(),
  /// max_nearest). The result is a property of the point set alone, not of the
  /// grid's layout.
  std::size_t nearest(glm::vec2 p, float radius, std::size_t k, std::size_t exclude,
                      std::span<GridNeighbour> out) const;

 private:
  std::size_t search(glm::vec2 p, float bound2, std::size_t k, std::size_t exclude, std::uint64_t* best) const;
  int cell_x(float x) const;
  int cell_y(float y) const;

  glm::vec2 origin_{0.0f};
  float cell_ = 1, inv_cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;    ///< cell c's points are [start_[c], start_[c+1])
  std::vector<std::uint32_t> index_;    ///< point indices, cell by cell
  std::vector<glm::vec2> position_;     ///< their positions, in the same order
  std::vector<std::uint32_t> cell_of_;  ///< build scratch: each point's cell
};

/// The blocking edges of a floor plan for avoidance, with what ORCA needs to know
/// about each, indexed in a uniform grid.
///
/// Polygons follow one convention: a counter-clockwise polygon is solid inside (a
/// wall rectangle, a pillar: solid_polygons(plan) gives these), a clockwise one is a
/// boundary that agents stay inside (the walkable floor's outline). Either way the
/// solid side of every directed edge a → b is on its left, so the edges are kept as
/// given and one rule (free side on the right) serves both.
class ObstacleSet {
 public:
  struct Edge {
    glm::vec2 a{0.0f}, b{0.0f};
    glm::vec2 direction{1.0f, 0.0f};       ///< unit, a → b
    glm::vec2 prev_direction{1.0f, 0.0f};  ///< unit direction of the polygon's edge that ends at a
    float length = 0;                      ///< m
    /// Whether the corner at `a` points into free space (a left turn from the
    /// previous edge, or straight on). Only at such a corner can this edge and the
    /// previous one have the same nearest point for an agent, and so give the same
    /// constraint twice (orca.cpp keeps one).
    bool convex_a = true;
  };

  ObstacleSet() = default;
  explicit ObstacleSet(std::span<const PlanPolygon> polygons, float cell_size = 1.0f) { build(polygons, cell_size); }

  /// Rebuilds from `polygons` with grid cells of `cell_size` m. Repeated
  /// consecutive vertices are dropped; a polygon left with 2 vertices is a wall of
  /// no thickness, solid on both sides (its two edges a → b and b → a); with fewer,
  /// it is skipped.
  void build(std::span<const PlanPolygon> polygons, float cell_size = 1.0f);

  std::span<const Edge> edges() const { return edges_; }
  bool empty() const { return edges_.empty(); }

  /// The indices of the edges that may pass within `radius` m of p (every edge that
  /// does, and some that do not), ascending and without repeats, in `out` (cleared
  /// first; no allocation once its capacity suffices).
  void edges_near(glm::vec2 p, float radius, std::vector<std::uint32_t>& out) const;

 private:
  std::vector<Edge> edges_;
  glm::vec2 origin_{0.0f};
  float cell_ = 1, inv_cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  ///< cell c's edges are cell_edges_[start_[c] .. start_[c+1])
  std::vector<std::uint32_t> cell_edges_;
};

// ---- SpatialGrid's templates ----

template <class PositionOf>
void SpatialGrid::build(std::size_t n, PositionOf&& position, float cell_size) {
  glm::vec2 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec2 p = position(i);
    lo.x = std::min(lo.x, p.x), lo.y = std::min(lo.y, p.y);
    hi.x = std::max(hi.x, p.x), hi.y = std::max(hi.y, p.y);
  }
  if (n == 0) lo = hi = glm::vec2(0.0f);
  cell_ = cell_size > 0 ? cell_size : 1.0f;
  // At most about 2 cells per point (and a floor for tiny sets): beyond that the
  // empty cells cost more to scan than the points they would separate.
  const double max_cells = std::max<double>(64.0, 2.0 * static_cast<double>(n));
  double w = static_cast<double>(hi.x) - lo.x, h = static_cast<double>(hi.y) - lo.y;
  if (!std::isfinite(w) || !std::isfinite(h)) w = h = 0;  // garbage in: one cell, never a hang
  for (;;) {
    const double cx = std::floor(w / cell_) + 1, cy = std::floor(h / cell_) + 1;
    if (cx * cy <= max_cells) break;
    cell_ *= 1.5f;
  }
  inv_cell_ = 1.0f / cell_;
  origin_ = lo;
  nx_ = static_cast<int>(std::floor(w / cell_)) + 1;
  ny_ = static_cast<int>(std::floor(h / cell_)) + 1;
  const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);

  start_.assign(cells + 1, 0);
  cell_of_.resize(n);
  index_.resize(n);
  position_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec2 p = position(i);
    const auto c = static_cast<std::uint32_t>(cell_y(p.y) * nx_ + cell_x(p.x));
    cell_of_[i] = c;
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  // Place each point at its cell's next free slot; going by ascending index keeps a
  // cell's points in index order. start_[c] is advanced as a cursor and then
  // restored by shifting (every cursor ends at the next cell's start).
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t slot = start_[cell_of_[i]]++;
    index_[slot] = static_cast<std::uint32_t>(i);
    position_[slot] = position(i);
  }
  for (std::size_t c = cells; c > 0; --c) start_[c] = start_[c - 1];
  start_[0] = 0;
}

inline int SpatialGrid::cell_x(float x) const { return detail::grid_cell((x - origin_.x) * inv_cell_, nx_); }
inline int SpatialGrid::cell_y(float y) const { return detail::grid_cell((y - origin_.y) * inv_cell_, ny_); }

template <class F>
void SpatialGrid::for_each_near(glm::vec2 p, float radius, F&& f) const {
  if (index_.empty() || !(radius > 0)) return;
  const float r2 = radius * radius;
  const int x0 = cell_x(p.x - radius), x1 = cell_x(p.x + radius);
  const int y0 = cell_y(p.y - radius), y1 = cell_y(p.y + radius);
  for (int y = y0; y <= y1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_);
    // The cells x0..x1 of one row are contiguous: one run of points.
    for (std::uint32_t s = start_[row + static_cast<std::size_t>(x0)],
                       e = start_[row + static_cast<std::size_t>(x1) + 1];
         s < e; ++s) {
      const glm::vec2 d = position_[s] - p;
      const float d2 = d.x * d.x + d.y * d.y;
      if (d2 < r2) f(static_cast<std::size_t>(index_[s]), d2);
    }
  }
}

}  // namespace simhuman::crowd
