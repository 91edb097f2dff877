// SpatialGrid's k-nearest query and ObstacleSet's construction and lookup (see
// spatial_grid.hpp). The k-nearest query is the hot part of avoidance after the
// linear program: it scans grid rows outwards from the agent's and narrows the
// search to the current k-th distance as soon as k points are found.
#include "systems/crowd/spatial_grid.hpp"

#include <bit>

namespace simhuman::crowd {

namespace {

// A neighbour as one ordered key: the squared distance's bits (a non-negative
// float's bit pattern orders as the float does) above the index, so "nearer, then
// lower index" is one integer comparison.
std::uint64_t key_of(float d2, std::uint32_t index) {
  return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(d2)) << 32) | index;
}

float cross(glm::vec2 a, glm::vec2 b) { return a.x * b.y - a.y * b.x; }

// Whether segment a..b meets the box [lo, hi] (Liang–Barsky clipping).
bool segment_meets_box(glm::vec2 a, glm::vec2 b, glm::vec2 lo, glm::vec2 hi) {
  float t0 = 0, t1 = 1;
  const glm::vec2 d = b - a;
  for (int axis = 0; axis < 2; ++axis) {
    if (d[axis] == 0) {
      if (a[axis] < lo[axis] || a[axis] > hi[axis]) return false;
      continue;
    }
    float ta = (lo[axis] - a[axis]) / d[axis], tb = (hi[axis] - a[axis]) / d[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

std::size_t SpatialGrid::search(glm::vec2 p, float bound2, std::size_t k, std::size_t exclude,
                                std::uint64_t* best) const {
  // Everything is a local here (not a lambda's reference capture), so the count
  // and the bound stay in registers across the stores into `best`.
  std::size_t m = 0;
  float limit2 = bound2;  // a point beyond this squared distance cannot enter
  // Points sit in the cell their rounded coordinates give, so a row's nominal band
  // is widened by a hair before it is judged too far.
  const float slack = 1e-4f * cell_ + 1e-6f;
  const float reach = std::sqrt(bound2);
  const int cy = cell_y(p.y), y0 = cell_y(p.y - reach), y1 = cell_y(p.y + reach);
  const glm::vec2* const pos = position_.data();
  const std::uint32_t* const idx = index_.data();
  bool down = true, up = true;
  // Rows outwards from p's own: cy, cy − 1, cy + 1, cy − 2, ...; a side stops at
  // the first row wholly beyond the current bound.
  for (int o = 0; down || up; ++o) {
    for (int side = 0; side < 2; ++side) {
      if (side == 1 && o == 0) continue;
      bool& alive = side == 0 ? down : up;
      const int y = side == 0 ? cy - o : cy + o;
      if (!alive) continue;
      if (y < y0 || y > y1) {
        alive = false;
        continue;
      }
      const float band_lo = origin_.y + static_cast<float>(y) * cell_, band_hi = band_lo + cell_;
      const float dy = std::max(0.0f, std::max(band_lo - p.y, p.y - band_hi) - slack);
      if (dy * dy > limit2) {
        alive = false;
        continue;
      }
      const float half = std::sqrt(limit2 - dy * dy) + slack;
      const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_);
      const std::uint32_t e = start_[row + static_cast<std::size_t>(cell_x(p.x + half)) + 1];
      for (std::uint32_t s = start_[row + static_cast<std::size_t>(cell_x(p.x - half))]; s < e; ++s) {
        const glm::vec2 d = pos[s] - p;
        const float d2 = d.x * d.x + d.y * d.y;
        if (d2 > limit2) continue;
        // Not full: strictly within the bound; full: not beyond the k-th (a tie
        // may still win on its index).
        if (m < k && d2 == limit2) continue;
        if (idx[s] == exclude) continue;
        const std::uint64_t key = key_of(d2, idx[s]);
        if (m == k && key >= best[k - 1]) continue;
        std::size_t j = m < k ? m++ : k - 1;
        for (; j > 0 && best[j - 1] > key; --j) best[j] = best[j - 1];
        best[j] = key;
        if (m == k) limit2 = std::bit_cast<float>(static_cast<std::uint32_t>(best[k - 1] >> 32));
      }
    }
  }
  return m;
}

std::size_t SpatialGrid::nearest(glm::vec2 p, float radius, std::size_t k, std::size_t exclude,
                                 std::span<GridNeighbour> out) const {
  k = std::min({k, out.size(), max_nearest});
  if (k == 0 || index_.empty() || !(radius > 0)) return 0;
  // The k best so far, sorted, as keys. k is small (ORCA's 10), so insertion into
  // a sorted array beats any heap.
  std::uint64_t best[max_nearest];
  std::size_t m = 0;
  // Searching the whole radius first scans far more than the k nearest need in a
  // dense crowd (before k are found nothing narrows it). So guess the k-th
  // distance from the density of the 3 × 3 cells around p and search that far:
  // when k are found within it they are the k nearest overall; when not (a sparse
  // spot), search the whole radius.
  const float r2 = radius * radius;
  {
    const int cx = cell_x(p.x), cy = cell_y(p.y);
    const int xa = std::max(cx - 1, 0), xb = std::min(cx + 1, nx_ - 1);
    const int ya = std::max(cy - 1, 0), yb = std::min(cy + 1, ny_ - 1);
    std::uint32_t count = 0;
    for (int y = ya; y <= yb; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_);
      count += start_[row + static_cast<std::size_t>(xb) + 1] - start_[row + static_cast<std::size_t>(xa)];
    }
    if (count > 0) {
      const float area = static_cast<float>((xb - xa + 1) * (yb - ya + 1)) * cell_ * cell_;
      // The disc that holds about 1.7·k points at that density.
      const float guess2 = 1.7f * static_cast<float>(k) * area / (3.14159265f * static_cast<float>(count));
      if (guess2 < r2) m = search(p, guess2, k, exclude, best);
    }
  }
  if (m < k) m = search(p, r2, k, exclude, best);
  for (std::size_t j = 0; j < m; ++j)
    out[j] = {std::bit_cast<float>(static_cast<std::uint32_t>(best[j] >> 32)), static_cast<std::uint32_t>(best[j])};
  return m;
}

void ObstacleSet::build(std::span<const PlanPolygon> polygons, float cell_size) {
  edges_.clear();
  std::vector<glm::vec2> v;
  for (const PlanPolygon& poly : polygons) {
    v.clear();
    for (const glm::vec2 q : poly)
      if (v.empty() || q != v.back()) v.push_back(q);
    while (v.size() > 1 && v.back() == v.front()) v.pop_back();
    const std::size_t n = v.size();
    if (n < 2) continue;
    for (std::size_t i = 0; i < n; ++i) {
      const glm::vec2 prev = v[(i + n - 1) % n], a = v[i], b = v[(i + 1) % n];
      Edge e;
      e.a = a;
      e.b = b;
      e.length = glm::distance(a, b);
      e.direction = (b - a) / e.length;
      e.prev_direction = glm::normalize(a - prev);
      // Solid is on the left of every edge, so a left turn (or none) at a is a
      // corner of the solid pointing into free space.
      e.convex_a = cross(e.prev_direction, e.direction) >= 0;
      edges_.push_back(e);
    }
  }

  cell_ = cell_size > 0 ? cell_size : 1.0f;
  nx_ = ny_ = 0;
  start_.assign(1, 0);
  cell_edges_.clear();
  if (edges_.empty()) return;
  glm::vec2 lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
  for (const Edge& e : edges_) {
    lo = glm::min(lo, glm::min(e.a, e.b));
    hi = glm::max(hi, glm::max(e.a, e.b));
  }
  // Keep the grid to a few million cells even for a huge plan with a small cell.
  for (;;) {
    const double cx = std::floor((static_cast<double>(hi.x) - lo.x) / cell_) + 1;
    const double cy = std::floor((static_cast<double>(hi.y) - lo.y) / cell_) + 1;
    if (cx * cy <= double(1 << 22)) break;
    cell_ *= 2;
  }
  inv_cell_ = 1.0f / cell_;
  origin_ = lo;
  nx_ = static_cast<int>(std::floor((hi.x - lo.x) / cell_)) + 1;
  ny_ = static_cast<int>(std::floor((hi.y - lo.y) / cell_)) + 1;
  const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);

  // Each edge goes into every cell its segment crosses (cells widened by a hair, so
  // an edge along a cell border is in both); two passes: count, then fill.
  const float pad = 1e-4f * cell_;
  auto for_each_cell = [&](const Edge& e, auto&& f) {
    const glm::vec2 elo = glm::min(e.a, e.b), ehi = glm::max(e.a, e.b);
    const int x0 = detail::grid_cell((elo.x - pad - origin_.x) * inv_cell_, nx_);
    const int x1 = detail::grid_cell((ehi.x + pad - origin_.x) * inv_cell_, nx_);
    const int y0 = detail::grid_cell((elo.y - pad - origin_.y) * inv_cell_, ny_);
    const int y1 = detail::grid_cell((ehi.y + pad - origin_.y) * inv_cell_, ny_);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::vec2 clo = origin_ + cell_ * glm::vec2(static_cast<float>(x), static_cast<float>(y));
        if (segment_meets_box(e.a, e.b, clo - pad, clo + cell_ + pad))
          f(static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(x));
      }
  };
  start_.assign(cells + 1, 0);
  for (const Edge& e : edges_) for_each_cell(e, [&](std::size_t c) { ++start_[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  cell_edges_.resize(start_[cells]);
  std::vector<std::uint32_t> cursor(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < edges_.size(); ++i)
    for_each_cell(edges_[i], [&](std::size_t c) { cell_edges_[cursor[c]++] = static_cast<std::uint32_t>(i); });
}

void ObstacleSet::edges_near(glm::vec2 p, float radius, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (edges_.empty()) return;
  const glm::vec2 lo = (p - radius - origin_) * inv_cell_, hi = (p + radius - origin_) * inv_cell_;
  // Entirely off the grid: no edge is that near.
  if (hi.x < 0 || hi.y < 0 || lo.x >= static_cast<float>(nx_) || lo.y >= static_cast<float>(ny_)) return;
  const int x0 = detail::grid_cell(lo.x, nx_), x1 = detail::grid_cell(hi.x, nx_);
  const int y0 = detail::grid_cell(lo.y, ny_), y1 = detail::grid_cell(hi.y, ny_);
  for (int y = y0; y <= y1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_);
    const std::uint32_t* first = cell_edges_.data() + start_[row + static_cast<std::size_t>(x0)];
    const std::uint32_t* last = cell_edges_.data() + start_[row + static_cast<std::size_t>(x1) + 1];
    out.insert(out.end(), first, last);
  }
  // A long edge lies in many cells; sorting also fixes the order the caller sees.
  if (out.size() > 1) {
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }
}

}  // namespace simhuman::crowd
