// Exact shortest paths over a navigation mesh's convex polygons (an internal part
// of systems/crowd/navmesh.cpp). Detour's A* costs a polygon corridor by its edges'
// midpoints, so around a table it may pick the longer side (measured on the bench's
// office: 1.8 % of 5,000 random paths over 1 % longer, the worst 12.6 %). This is
// Polyanya (Cui, Harabor, Grastien, "Compromise-free Pathfinding on a Navigation
// Mesh", IJCAI 2017): a best-first search whose nodes are a root (the start or a
// mesh vertex a path turns at) and an interval of a polygon edge seen from it, with
// the exact Euclidean distance as its cost and a lower bound through the interval
// as its heuristic; the first goal taken from the queue is the shortest path.
// Written from the paper's description.
//
// Coordinates: floor (x, z) in metres, as doubles.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

namespace simhuman::crowd::detail {

/// Convex polygons sharing vertices, with their neighbours across each edge.
struct SearchMesh {
  std::vector<glm::dvec2> verts;
  std::vector<std::int32_t> first{0};   ///< per polygon, its first slot; one more at the end
  std::vector<std::int32_t> vert;       ///< per slot: a vertex, counter-clockwise around the polygon
  std::vector<std::int32_t> neighbour;  ///< per slot: the polygon across edge (slot, next slot); −1 none
  std::vector<std::int32_t> opposite;   ///< per slot: the neighbour's slot of the same edge; −1 none
  std::vector<std::uint8_t> corner;     ///< per vertex: on the mesh's boundary (where a shortest path may turn)
  std::vector<std::int32_t> component;  ///< per polygon: polygons reachable from one another share it

  int polygons() const { return static_cast<int>(first.size()) - 1; }
  int next_slot(int slot, int poly) const { return slot + 1 < first[poly + 1] ? slot + 1 : first[poly]; }
  /// Adds a convex polygon: its vertices (either orientation) and, per edge from
  /// vertex i to i + 1, the neighbouring polygon's index or −1.
  void add_polygon(std::span<const std::int32_t> vertices, std::span<const std::int32_t> neighbours);
  /// Fills opposite, corner and component once every polygon is in.
  void finish();
  /// The point of polygon `poly` nearest to q.
  glm::dvec2 closest_point(int poly, glm::dvec2 q) const;
};

/// A set of 64-bit keys cleared in O(1), for the search's bookkeeping (open
/// addressing, no allocation once grown).
class KeySet {
 public:
  /// Adds `key`; false when it was there already.
  bool insert(std::uint64_t key);
  void clear() { ++stamp_ == 0 ? reset() : void(size_ = 0); }

 private:
  void reset();
  void grow();
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> stamps_;  // a slot is in use when its stamp is the current one
  std::uint32_t stamp_ = 1;
  std::size_t size_ = 0;
};

/// One thread's search state, reused between searches.
class PathSearch {
 public:
  /// A place to reach: a point and the polygon it lies in.
  struct Goal {
    int poly;
    glm::dvec2 pos;
  };
  struct Found {
    std::vector<glm::dvec2> path;  ///< the start, each turn (a mesh vertex), the goal
    std::size_t goal;              ///< which of the goals
  };
  /// The shortest path from `start` (in polygon start_poly) to the nearest of
  /// `goals` (one search however many). None when no goal is in start's component,
  /// or the search passed `max_nodes` nodes.
  std::optional<Found> run(const SearchMesh& mesh, int start_poly, glm::dvec2 start, std::span<const Goal> goals,
                           std::size_t max_nodes = 1u << 20);

 private:
  struct Root {
    glm::dvec2 pos;
    std::int32_t parent;  // −1: the start
    std::int32_t vertex;  // the mesh vertex it is at, −1 none (the start, or a turn into the goal's polygon)
    double g;             // m from the start
  };
  struct Node {
    std::int32_t root;
    std::int32_t poly;  // the polygon entered across the interval; −1: the goal
    std::int32_t slot;  // the polygon's slot of the edge the interval is on; for a goal, goals_'s index
    glm::dvec2 left, right;
    double f;
  };
  struct Order {
    const std::vector<Node>* nodes;
    bool operator()(std::int32_t a, std::int32_t b) const { return (*nodes)[a].f > (*nodes)[b].f; }
  };

  void expand(const Node& n);
  void expand_seen(std::int32_t root, std::int32_t poly, std::int32_t entry_slot);
  void push(std::int32_t root, std::int32_t poly, std::int32_t slot, glm::dvec2 left, glm::dvec2 right);
  void push_goal(std::int32_t root, glm::dvec2 turn, bool turns, std::size_t goal);
  bool has_goal(int poly) const;
  bool only_goals(int poly) const;
  double heuristic(glm::dvec2 r, glm::dvec2 left, glm::dvec2 right) const;
  std::int32_t turn_root(std::int32_t root, std::int32_t vertex);

  const SearchMesh* mesh_ = nullptr;
  std::vector<Goal> goals_;              // the goals in the start's component
  std::vector<std::size_t> goal_index_;  // goals_[i] is the caller's goals[goal_index_[i]]
  std::vector<Root> roots_;
  std::vector<Node> nodes_;
  std::vector<std::int32_t> heap_;
  std::vector<std::int32_t> fresh_;      // the nodes the expansion under way made
  std::vector<double> best_g_;           // per vertex: the cheapest root there so far this search
  std::vector<std::int32_t> best_root_;  // per vertex: that root
  std::vector<std::uint32_t> stamp_;     // per vertex: the search best_g_ belongs to
  std::uint32_t search_ = 0;
  KeySet seen_;  // (root, polygon) wholly expanded from a root on its boundary
  KeySet made_;  // nodes made this search (a hash of root, edge and interval)
};

}  // namespace simhuman::crowd::detail
