// Skinning: joint world matrices -> deformed body vertices (positions and normals).
//
//   auto skin = systems::make_skin(*body, SkinMode::linear_blend);  // once per body
//   SkinnedMesh out;
//   systems::skin_vertices(*skin, joint_matrices, out);              // per human, per tick
//
// Two modes (components/skin.hpp): the dissertation's continuous skin, and linear
// blend skinning with weights computed at load time from the segments. For a
// joint J with parent P, a vertex x gets the weight t = smoothstep(−h, h, s) of J
// and 1 − t of P, where s is x's distance along J's bone (from J's centre towards
// its children, or towards its segment's centroid for a leaf) and the half-width h
// is `band` times the shorter of the two segments; P's vertices get the same
// blend near J (within the region of J's seam). Seam vertices copy their owner's
// weights, so vertices that coincide in the rest pose coincide in every pose.
// Weights are quantised to multiples of 2^-16 that sum to exactly 1, so identity
// matrices reproduce the rest mesh bit for bit.
#pragma once
#include <memory>
#include <span>

#include <glm/mat4x4.hpp>

#include "components/body_asset.hpp"
#include "components/person.hpp"
#include "components/skin.hpp"
#include "components/transform.hpp"
#include "ecs/system.hpp"
#include "ecs/world.hpp"

namespace simhuman::systems {

struct SkinOptions {
  /// Half-width of each joint's blend band as a fraction of the shorter adjacent
  /// segment (distance between joint centres, or to a leaf segment's far end).
  float band = 0.3f;
};

/// Builds the shared skin of a body. Throws std::invalid_argument if a mesh is
/// moved by no joint while the body has none, or there are more than 65535 joints.
std::shared_ptr<const SkinAsset> make_skin(const BodyAsset& body, SkinMode mode, const SkinOptions& options = {});

/// Skins every vertex with one world matrix per joint (JointTransform::world order
/// = BodyModel joint order). Normals of blended vertices are renormalised when
/// `normalize_normals` is set (rigidly moved ones stay unit length anyway).
/// Throws std::invalid_argument if joint_world has the wrong size.
void skin_vertices(const SkinAsset& skin, std::span<const glm::mat4> joint_world, SkinnedMesh& out,
                   bool normalize_normals = true);

/// The same without the AVX2 kernels (the portable reference; for tests).
void skin_vertices_baseline(const SkinAsset& skin, std::span<const glm::mat4> joint_world, SkinnedMesh& out,
                            bool normalize_normals = true);

/// The instruction set skin_vertices uses here: "avx2" or "baseline".
const char* skinning_kernel_name();

/// Gives the person a SkinnedBody (the skin shared by every person of the same body
/// and mode in this world) and skins it once. Needs the person's Skeleton
/// (attach_skeleton is called if missing). Throws ecs::Error for a non-person.
void attach_skin(ecs::World& w, ecs::Entity person, SkinMode mode = SkinMode::linear_blend);

/// One tick: skins every person with a SkinnedBody from its joints' JointTransforms.
/// Run after the skeleton system. Persons are skinned in parallel with a pool.
void skin_people_system(ecs::Query<const Person, SkinnedBody> people, ecs::Query<const JointTransform> joints);
/// The same over a whole world, single-threaded.
void skin_people(ecs::World& w);

}  // namespace simhuman::systems
