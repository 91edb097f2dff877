// Skins: how a body's vertices follow its joints. A SkinAsset is derived once from
// a BodyAsset (systems::make_skin) and shared by every human of that body; each
// human's skinned vertices live in its SkinnedBody.
//
// The skin's vertices are all the body's mesh vertices, concatenated in mesh
// order and then re-ordered into partitions for the skinning kernels: first the
// one-influence vertices grouped by joint, then those with 2, 3 and 4 influences.
// `skin_index` maps (mesh, vertex) to the skin order; the triangles are already in
// skin indices. Because the rest pose is the bind pose, a vertex's skinned
// position is sum_i w_i * JointTransform(joint_i).world * rest_position.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

namespace simhuman {

enum class SkinMode : std::uint8_t {
  /// The dissertation's continuous skin (Design §4.2): every vertex follows the
  /// joint of its own segment, except seam vertices, which follow the joint of the
  /// vertex they coincide with in the parent segment; the child's seam polygons stretch.
  continuous,
  /// Linear blend skinning: weights blend smoothly across each joint over a band
  /// (up to 4 influences per vertex); seam vertices take their owner's weights, so
  /// coincident vertices stay coincident.
  linear_blend,
};

/// A run of skin vertices [begin, end) with `influences` joints each. For one
/// influence the run shares `joint`; otherwise the per-vertex joints and weights
/// start at SkinAsset::influence_joints[first_influence] (influences per vertex, in order).
struct SkinPartition {
  std::uint32_t begin = 0, end = 0;
  std::uint8_t influences = 1;
  std::uint16_t joint = 0;
  std::uint32_t first_influence = 0;
};

struct SkinAsset {
  SkinMode mode = SkinMode::linear_blend;
  std::uint32_t vertex_count = 0;
  std::uint32_t joint_count = 0;
  /// Rest pose (model space) in skin order as six planes of vertex_count floats:
  /// px, py, pz, nx, ny, nz.
  std::vector<float> rest;
  std::vector<SkinPartition> partitions;
  std::vector<std::uint16_t> influence_joints;  ///< for partitions with 2+ influences
  std::vector<float> influence_weights;         ///< same layout; each vertex's weights sum to exactly 1
  /// Per vertex in skin order, up to 4 (joint, weight) pairs padded with weight 0
  /// (for GPU skinning and inspection).
  std::vector<std::array<std::uint16_t, 4>> vertex_joints;
  std::vector<std::array<float, 4>> vertex_weights;
  std::vector<std::vector<std::uint32_t>> skin_index;   ///< [mesh][vertex] -> skin vertex
  std::vector<std::uint32_t> mesh_of;                   ///< skin vertex -> mesh
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< all meshes' triangles, skin indices
  std::vector<glm::vec3> face_colors;                   ///< per triangle, linear RGB
  std::vector<std::uint32_t> mesh_first_triangle;       ///< per mesh, plus one past the end
};

/// Skinned vertices: six planes of `count` floats (px, py, pz, nx, ny, nz), world space.
struct SkinnedMesh {
  std::uint32_t count = 0;
  std::vector<float> data;
  glm::vec3 position(std::uint32_t i) const { return {data[i], data[count + i], data[2 * count + i]}; }
  glm::vec3 normal(std::uint32_t i) const { return {data[3 * count + i], data[4 * count + i], data[5 * count + i]}; }
};

/// On a person entity (systems::attach_skin): its skin and this tick's skinned vertices.
struct SkinnedBody {
  std::shared_ptr<const SkinAsset> skin;
  SkinnedMesh mesh;
};

}  // namespace simhuman
