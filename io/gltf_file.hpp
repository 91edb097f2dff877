// glTF 2.0 export (binary .glb, through tinygltf from Debian's libtinygltf-dev):
// skinned humans with their skeletons, and balls, still or animated.
//
// What a file holds (docs/gltf.md):
// * per body: one set of vertex accessors (POSITION, NORMAL, JOINTS_0 as unsigned
//   short, WEIGHTS_0; the skin's up to four influences per vertex, summing to one)
//   and one primitive per face colour (a material each: baseColorFactor the colour,
//   linear RGB as glTF has it, times the person's tint; metallic 0, roughness 0.8);
// * per person: a node with its root (translation, rotation about +Y), under it the
//   joint nodes as the body's tree (translation: the rest centre from the parent's;
//   rotation: the joint's Rx·Ry·Rz as a quaternion), a skin over them whose inverse
//   bind matrices are T(−rest centre) (the rest pose is the bind pose), and a mesh
//   node at the scene's root using that skin;
// * per ball: a node with a sphere mesh;
// * with more than one frame: one animation, "run", sampling at the given times the
//   people's roots (translation, rotation), every joint's rotation, and every ball's
//   translation (LINEAR; successive quaternions kept on one side, so no flips).
// Metres, +Y up, the bodies facing +Z: the project's axes are glTF's.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "components/body_model.hpp"
#include "components/person.hpp"
#include "components/skin.hpp"

namespace simhuman::io {

struct GltfBody {
  const BodyModel* model = nullptr;  ///< joint names, parents and rest centres
  const SkinAsset* skin = nullptr;   ///< vertices, influences, triangles and face colours
};

struct GltfPerson {
  std::size_t body = 0;  ///< index into GltfExport::bodies
  /// Its root node's name; its joints' are NAME_JOINT and its mesh node's NAME_body.
  /// (Viewers such as three.js turn spaces and the characters []./: in names into
  /// others, so `simhuman export` names people person_0, person_1, ...)
  std::string name;
  glm::vec3 tint{1.0f};                        ///< multiplies the body's colours (components/appearance.hpp)
  std::vector<std::vector<glm::vec3>> angles;  ///< [frame][joint], radians (Rx·Ry·Rz)
  std::vector<RootTransform> root;             ///< [frame]
};

struct GltfBall {
  std::string name;
  float radius = 0.11f;                 ///< m
  glm::vec3 colour{0.9f, 0.45f, 0.1f};  ///< linear RGB
  std::vector<glm::vec3> position;      ///< [frame], m
};

struct GltfExport {
  std::vector<GltfBody> bodies;
  std::vector<GltfPerson> people;
  std::vector<GltfBall> balls;
  std::vector<float> times{0.0f};  ///< s, increasing; one frame: a still, no animation
  std::string generator = "simhuman";
};

/// The GLB bytes. Throws std::invalid_argument when the export is inconsistent (a
/// body without model or skin, a person of an unknown body, frame counts that differ
/// from `times`, angles per frame other than the body's joints, non-finite values,
/// times not increasing).
std::vector<std::uint8_t> to_glb(const GltfExport& e);
/// Writes to_glb atomically. Throws FileError when it cannot.
void write_glb(const GltfExport& e, const std::filesystem::path& path);

}  // namespace simhuman::io
