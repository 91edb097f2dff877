// Polyanya over a SearchMesh (any_angle.hpp). Terms: a node is a root r (where
// the path last turned, with its distance g from the start) and an interval
// [left, right] of an edge of the polygon P the path enters there; "left" and
// "right" as seen from r looking into P. Expanding it projects the two rays
// r→right and r→left through P: the parts of P's other edges between the rays are
// seen from r (same root); a part beyond the right ray is seen only by turning at
// the edge's right end, when the interval reaches it and it is a corner (the same
// on the left). A root on P's own boundary sees all of P.
#include "systems/crowd/any_angle.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>

#include <glm/geometric.hpp>

namespace simhuman::crowd::detail {

namespace {

// m: points closer than this are one, a point this near a line is on it.
constexpr double kEps = 1e-7;

double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

// The signed distance of c from the line through a and b, positive on its left.
double side(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  const double len = glm::length(b - a);
  return len > 0 ? cross(b - a, c - a) / len : 0.0;
}

// The line from `from` through a point, for side() against many points.
struct Ray {
  glm::dvec2 from, dir;  // dir: unit length, or zero when the points are one
};
Ray ray(glm::dvec2 from, glm::dvec2 to) {
  const double len = glm::length(to - from);
  return {from, len > 0 ? (to - from) / len : glm::dvec2(0.0)};
}
double ray_side(const Ray& ray, glm::dvec2 c) { return cross(ray.dir, c - ray.from); }

// A lower bound on any path from r through a point of left..right to g: straight
// when the line r→g (g mirrored onto the far side) crosses the interval, else by
// the better end.
double through(glm::dvec2 r, glm::dvec2 left, glm::dvec2 right, glm::dvec2 g) {
  const glm::dvec2 d = right - left;
  const double len2 = glm::dot(d, d);
  auto by_ends = [&] {
    return std::min(glm::distance(r, left) + glm::distance(left, g), glm::distance(r, right) + glm::distance(right, g));
  };
  if (len2 < kEps * kEps) return by_ends();
  const double sr = cross(d, r - left);
  double sg = cross(d, g - left);
  glm::dvec2 gm = g;
  if (sr * sg > 0) {
    gm = g - (2 * sg / len2) * glm::dvec2(-d.y, d.x);
    sg = -sg;
  }
  if (sr == sg) return glm::distance(r, g);  // both on the line
  const glm::dvec2 x = r + (sr / (sr - sg)) * (gm - r);
  const double t = glm::dot(x - left, d) / len2;
  return t >= 0 && t <= 1 ? glm::distance(r, gm) : by_ends();
}

// A 64-bit mix (SplitMix64's finaliser) for hashing search nodes.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Narrows [lo, hi] to where a + (b − a)·λ ≥ c.
void at_least(double a, double b, double c, double& lo, double& hi) {
  const double d = b - a;
  if (std::abs(d) < 1e-15) {
    if (a < c) lo = 1, hi = 0;
    return;
  }
  const double x = (c - a) / d;
  if (d > 0)
    lo = std::max(lo, x);
  else
    hi = std::min(hi, x);
}

}  // namespace

void KeySet::reset() {
  std::fill(stamps_.begin(), stamps_.end(), 0);
  stamp_ = 1;
  size_ = 0;
}

void KeySet::grow() {
  std::vector<std::uint64_t> keys;
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (stamps_[i] == stamp_) keys.push_back(keys_[i]);
  const std::size_t n = std::max<std::size_t>(64, 2 * keys_.size());
  keys_.assign(n, 0);
  stamps_.assign(n, 0);
  stamp_ = 1;
  size_ = 0;
  for (const std::uint64_t k : keys) insert(k);
}

bool KeySet::insert(std::uint64_t key) {
  if (2 * (size_ + 1) > keys_.size()) grow();
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t i = mix(key) & mask;; i = (i + 1) & mask) {
    if (stamps_[i] != stamp_) {
      stamps_[i] = stamp_;
      keys_[i] = key;
      ++size_;
      return true;
    }
    if (keys_[i] == key) return false;
  }
}

void SearchMesh::add_polygon(std::span<const std::int32_t> vertices, std::span<const std::int32_t> neighbours) {
  const std::size_t n = vertices.size();
  double area2 = 0;
  for (std::size_t i = 0; i < n; ++i) area2 += cross(verts[vertices[i]], verts[vertices[(i + 1) % n]]);
  for (std::size_t k = 0; k < n; ++k) {
    if (area2 >= 0) {
      vert.push_back(vertices[k]);
      neighbour.push_back(neighbours[k]);
    } else {
      // Reversed: edge (k, k+1) is the original edge (n−2−k, n−1−k).
      vert.push_back(vertices[n - 1 - k]);
      neighbour.push_back(neighbours[(2 * n - 2 - k) % n]);
    }
  }
  first.push_back(static_cast<std::int32_t>(vert.size()));
}

void SearchMesh::finish() {
  const int np = polygons();
  opposite.assign(vert.size(), -1);
  for (int p = 0; p < np; ++p)
    for (int k = first[p]; k < first[p + 1]; ++k) {
      const int q = neighbour[k];
      if (q < 0) continue;
      for (int m = first[q]; m < first[q + 1]; ++m)
        if (neighbour[m] == p && vert[m] == vert[next_slot(k, p)] && vert[next_slot(m, q)] == vert[k]) opposite[k] = m;
      if (opposite[k] < 0) neighbour[k] = -1;  // not shared both ways: treat as a wall
    }
  corner.assign(verts.size(), 0);
  for (int p = 0; p < np; ++p)
    for (int k = first[p]; k < first[p + 1]; ++k)
      if (neighbour[k] < 0) corner[vert[k]] = corner[vert[next_slot(k, p)]] = 1;
  component.assign(static_cast<std::size_t>(np), -1);
  std::vector<int> stack;
  for (int p = 0, c = 0; p < np; ++p) {
    if (component[p] >= 0) continue;
    component[p] = c;
    stack.assign(1, p);
    while (!stack.empty()) {
      const int a = stack.back();
      stack.pop_back();
      for (int k = first[a]; k < first[a + 1]; ++k)
        if (neighbour[k] >= 0 && component[neighbour[k]] < 0)
          component[neighbour[k]] = c, stack.push_back(neighbour[k]);
    }
    ++c;
  }
}

glm::dvec2 SearchMesh::closest_point(int poly, glm::dvec2 q) const {
  bool inside = true;
  glm::dvec2 best = q;
  double best_d = 1e300;
  for (int k = first[poly]; k < first[poly + 1]; ++k) {
    const glm::dvec2 a = verts[vert[k]], b = verts[vert[next_slot(k, poly)]];
    if (side(a, b, q) < 0) inside = false;
    const glm::dvec2 d = b - a;
    const double len2 = glm::dot(d, d);
    const double t = len2 > 0 ? std::clamp(glm::dot(q - a, d) / len2, 0.0, 1.0) : 0.0;
    const glm::dvec2 c = a + t * d;
    if (glm::distance(c, q) < best_d) best_d = glm::distance(c, q), best = c;
  }
  return inside ? q : best;
}

std::optional<PathSearch::Found> PathSearch::run(const SearchMesh& mesh, int start_poly, glm::dvec2 start,
                                                 std::span<const Goal> goals, std::size_t max_nodes) {
  goals_.clear();
  goal_index_.clear();
  for (std::size_t i = 0; i < goals.size(); ++i)
    if (mesh.component[goals[i].poly] == mesh.component[start_poly])
      goals_.push_back(goals[i]), goal_index_.push_back(i);
  if (goals_.empty()) return std::nullopt;
  if (goals_.size() == 1 && goals_[0].poly == start_poly) return Found{{start, goals_[0].pos}, goal_index_[0]};
  mesh_ = &mesh;
  roots_.clear();
  nodes_.clear();
  heap_.clear();
  seen_.clear();
  made_.clear();
  if (stamp_.size() != mesh.verts.size() || ++search_ == 0) {
    stamp_.assign(mesh.verts.size(), 0);
    best_g_.assign(mesh.verts.size(), 0);
    best_root_.assign(mesh.verts.size(), -1);
    search_ = 1;
  }
  roots_.push_back(Root{start, -1, -1, 0.0});
  const Order order{&nodes_};
  auto queue_fresh = [&] {
    for (const std::int32_t i : fresh_) {
      heap_.push_back(i);
      std::push_heap(heap_.begin(), heap_.end(), order);
    }
    fresh_.clear();
  };
  fresh_.clear();
  expand_seen(0, start_poly, -1);
  queue_fresh();
  // The first goal node taken is the shortest way; nodes as cheap are still taken
  // so that a tie between goals goes to the lower index.
  std::int32_t best = -1;
  while (!heap_.empty()) {
    if (best >= 0 && nodes_[heap_.front()].f > nodes_[best].f + kEps) break;
    std::pop_heap(heap_.begin(), heap_.end(), order);
    const std::int32_t i = heap_.back();
    heap_.pop_back();
    Node n = nodes_[i];
    if (n.poly < 0) {
      if (best < 0 ||
          goal_index_[static_cast<std::size_t>(n.slot)] < goal_index_[static_cast<std::size_t>(nodes_[best].slot)])
        best = i;
      continue;
    }
    // A cheaper way to this node's root was found after it was made.
    const Root& root = roots_[n.root];
    if (root.vertex >= 0 && root.g > best_g_[root.vertex] + kEps) continue;
    // An expansion that leaves one way on with the same root goes on at once (the
    // paper's intermediate pruning: no queue for polygons merely passed through).
    for (;;) {
      expand(n);
      if (nodes_.size() > max_nodes) return std::nullopt;
      if (fresh_.size() != 1 || nodes_[fresh_[0]].poly < 0 || nodes_[fresh_[0]].root != n.root) break;
      n = nodes_[fresh_[0]];
      fresh_.clear();
    }
    queue_fresh();
  }
  if (best < 0) return std::nullopt;
  const Node& n = nodes_[best];
  std::vector<glm::dvec2> path{goals_[static_cast<std::size_t>(n.slot)].pos};
  for (std::int32_t r = n.root; r >= 0; r = roots_[r].parent) {
    // A root on the straight line between its neighbours (collinear vertices along
    // a wall) is no turn: left out.
    const glm::dvec2 p = roots_[r].pos;
    if (r > 0 && roots_[r].parent >= 0 && std::abs(side(roots_[roots_[r].parent].pos, path.back(), p)) <= kEps &&
        glm::dot(p - roots_[roots_[r].parent].pos, path.back() - p) > 0)
      continue;
    path.push_back(p);
  }
  std::reverse(path.begin(), path.end());
  return Found{std::move(path), goal_index_[static_cast<std::size_t>(n.slot)]};
}

void PathSearch::push(std::int32_t root, std::int32_t poly, std::int32_t slot, glm::dvec2 left, glm::dvec2 right) {
  // A dead end (no way out but back) is no use unless the goal is there.
  const SearchMesh& m = *mesh_;
  if (!has_goal(poly)) {
    bool way_on = false;
    for (int k = m.first[poly]; k < m.first[poly + 1] && !way_on; ++k) way_on = k != slot && m.neighbour[k] >= 0;
    if (!way_on) return;
  }
  // The same node made twice (two expansions with one root projecting onto the same
  // part of an edge) is kept once; the interval's ends to a micrometre.
  std::uint64_t h = mix(static_cast<std::uint64_t>(root) << 32 | static_cast<std::uint32_t>(slot));
  for (const double v : {left.x, left.y, right.x, right.y})
    h = mix(h ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(v * 1e6)));
  if (!made_.insert(h)) return;
  const Root& r = roots_[root];
  nodes_.push_back(Node{root, poly, slot, left, right, r.g + heuristic(r.pos, left, right)});
  fresh_.push_back(static_cast<std::int32_t>(nodes_.size() - 1));
}

// Goal `goal` (goals_'s index), seen straight from `root` or by turning at `turn`
// (a root made for it).
void PathSearch::push_goal(std::int32_t root, glm::dvec2 turn, bool turns, std::size_t goal) {
  if (turns) {
    const Root r = roots_[root];
    roots_.push_back(Root{turn, root, -1, r.g + glm::distance(r.pos, turn)});
    root = static_cast<std::int32_t>(roots_.size() - 1);
  }
  const Root& r = roots_[root];
  const glm::dvec2 g = goals_[goal].pos;
  nodes_.push_back(Node{root, -1, static_cast<std::int32_t>(goal), g, g, r.g + glm::distance(r.pos, g)});
  fresh_.push_back(static_cast<std::int32_t>(nodes_.size() - 1));
}

bool PathSearch::has_goal(int poly) const {
  return std::any_of(goals_.begin(), goals_.end(), [&](const Goal& g) { return g.poly == poly; });
}
bool PathSearch::only_goals(int poly) const {
  return std::all_of(goals_.begin(), goals_.end(), [&](const Goal& g) { return g.poly == poly; });
}

// The least of the lower bounds through the interval to each goal.
double PathSearch::heuristic(glm::dvec2 r, glm::dvec2 left, glm::dvec2 right) const {
  double h = DBL_MAX;
  for (const Goal& g : goals_) h = std::min(h, through(r, left, right, g.pos));
  return h;
}

// A root at mesh vertex `vertex` after `root`; −1 when a root there is already cheaper.
std::int32_t PathSearch::turn_root(std::int32_t root, std::int32_t vertex) {
  const Root r = roots_[root];
  const double g = r.g + glm::distance(r.pos, mesh_->verts[vertex]);
  if (stamp_[vertex] == search_) {
    // A dearer root there is pruned. An equally cheap one is that root again (by
    // another node, or along a straight line through collinear vertices): it is
    // shared, its successors still made, so equal ways do not multiply.
    if (g > best_g_[vertex] + kEps) return -1;
    if (g >= best_g_[vertex] - kEps) return best_root_[vertex];
  }
  stamp_[vertex] = search_;
  best_g_[vertex] = g;
  roots_.push_back(Root{mesh_->verts[vertex], root, vertex, g});
  best_root_[vertex] = static_cast<std::int32_t>(roots_.size() - 1);
  return best_root_[vertex];
}

// `root` lies on polygon `poly`'s boundary and sees all of it: every edge but the
// one it came in by is a successor, whole. Once per root and polygon (a root on a
// vertex inside the mesh would otherwise circle its fan of polygons for ever).
void PathSearch::expand_seen(std::int32_t root, std::int32_t poly, std::int32_t entry_slot) {
  if (!seen_.insert(static_cast<std::uint64_t>(root) << 32 | static_cast<std::uint32_t>(poly))) return;
  for (std::size_t i = 0; i < goals_.size(); ++i)
    if (goals_[i].poly == poly) push_goal(root, {}, false, i);
  // With every goal here the search need go no farther: once in a convex polygon a
  // straight line reaches anything in it.
  if (only_goals(poly)) return;
  const SearchMesh& m = *mesh_;
  for (int k = m.first[poly]; k < m.first[poly + 1]; ++k) {
    if (k == entry_slot || m.neighbour[k] < 0) continue;
    push(root, m.neighbour[k], m.opposite[k], m.verts[m.vert[m.next_slot(k, poly)]], m.verts[m.vert[k]]);
  }
}

void PathSearch::expand(const Node& n) {
  const SearchMesh& m = *mesh_;
  const int poly = n.poly, e = n.slot, en = m.next_slot(e, poly);
  const glm::dvec2 r = roots_[n.root].pos;
  const std::int32_t u = m.vert[e], w = m.vert[en];  // the entry edge's left and right ends
  const glm::dvec2 U = m.verts[u], W = m.verts[w];
  const double off = side(U, W, r);  // negative: r is outside the polygon, behind the entry edge
  if (off > kEps) return;            // cannot happen: the interval was seen from the other side
  if (off >= -kEps) {
    // On the edge's line. On the edge, r sees all of the polygon. Beyond an end it
    // sees the edge end-on: the way on turns at that end (when a corner), which
    // then sees all of the polygon.
    const double t = glm::dot(r - U, W - U) / glm::dot(W - U, W - U);
    if (t >= -kEps && t <= 1 + kEps) return expand_seen(n.root, poly, e);
    const bool near_u = t < 0;
    const std::int32_t v = near_u ? u : w;
    if (!m.corner[v] || glm::distance(near_u ? n.left : n.right, m.verts[v]) > kEps) return;
    const std::int32_t turned = turn_root(n.root, v);
    if (turned >= 0) expand_seen(turned, poly, e);
    return;
  }
  const glm::dvec2 L = n.left, R = n.right;
  const bool right_end = glm::distance(R, W) <= kEps && m.corner[w];
  const bool left_end = glm::distance(L, U) <= kEps && m.corner[u];
  for (std::size_t i = 0; i < goals_.size(); ++i) {
    if (goals_[i].poly != poly) continue;
    // Seen within the rays, or by turning at the interval's end on its side (a
    // root when that end is a corner; a turn at an interval's inner end is a valid
    // way, if not the shortest, which another node then finds).
    const double sr = side(r, R, goals_[i].pos), sl = side(r, L, goals_[i].pos);
    if (sr >= -kEps && sl <= kEps) {
      push_goal(n.root, {}, false, i);
      continue;
    }
    const bool right = sr < -kEps;
    const std::int32_t vertex = right ? (right_end ? w : -1) : (left_end ? u : -1);
    if (vertex < 0) {
      push_goal(n.root, right ? R : L, true, i);
      continue;
    }
    const std::int32_t t = turn_root(n.root, vertex);
    if (t >= 0) push_goal(t, {}, false, i);
  }
  if (only_goals(poly)) return;
  const Ray right_ray = ray(r, R), left_ray = ray(r, L);
  const std::int32_t root_w = right_end ? turn_root(n.root, w) : -1;
  const std::int32_t root_u = left_end ? turn_root(n.root, u) : -1;
  for (int k = en; k != e; k = m.next_slot(k, poly)) {
    const std::int32_t q = m.neighbour[k];
    if (q < 0) continue;
    const glm::dvec2 s = m.verts[m.vert[k]], t = m.verts[m.vert[m.next_slot(k, poly)]];
    auto at = [&](double l) { return s + l * (t - s); };
    // Along the edge s→t: a side of the right ray and of the left ray, both linear.
    const double r0 = ray_side(right_ray, s), r1 = ray_side(right_ray, t), l0 = ray_side(left_ray, s),
                 l1 = ray_side(left_ray, t);
    double lo = 0, hi = 1;
    at_least(r0, r1, -kEps, lo, hi);    // left of the right ray
    at_least(-l0, -l1, -kEps, lo, hi);  // right of the left ray
    if (lo <= hi) push(n.root, q, m.opposite[k], at(hi), at(lo));
    if (root_w >= 0) {
      double a = 0, b = 1;
      at_least(-r0, -r1, -kEps, a, b);  // right of the right ray: seen from w
      if (a <= b) push(root_w, q, m.opposite[k], at(b), at(a));
    }
    if (root_u >= 0) {
      double a = 0, b = 1;
      at_least(l0, l1, -kEps, a, b);  // left of the left ray: seen from u
      if (a <= b) push(root_u, q, m.opposite[k], at(b), at(a));
    }
  }
}

}  // namespace simhuman::crowd::detail
