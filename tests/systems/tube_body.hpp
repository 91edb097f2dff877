// Synthetic bodies for the skeleton, skinning and render tests and benchmarks:
// chains of closed tubes whose consecutive segments share their seam ring
// (bit-identical positions), like the generated bodies' continuous skin.
#pragma once
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "components/body_model.hpp"

namespace simhuman::test_bodies {

/// Appends a chain of joints names[i] at points[i] (points has one more entry: the
/// far end of the last segment), the first hanging from joint `parent` (-1: a root).
/// Segment i is a tube from points[i] to points[i+1] of `rings` rings of `sides`
/// vertices, radius interpolated linearly between radii[i] and radii[i+1]; ring 0
/// of segment i+1 is bit-identical to the last ring of segment i. The first and
/// last segments are closed by a centre vertex. Limits are ±2 rad on every axis.
inline void add_tube_chain(BodyModel& b, int parent, const std::vector<std::string>& names,
                           const std::vector<glm::vec3>& points, const std::vector<float>& radii, int sides = 16,
                           int rings = 8) {
  const float two_pi = 2.0f * std::numbers::pi_v<float>;
  const std::size_t n = names.size();
  for (std::size_t s = 0; s < n; ++s) {
    Mesh m;
    m.name = names[s];
    const glm::vec3 a = points[s], e = points[s + 1];
    const glm::vec3 axis = glm::normalize(e - a);
    const glm::vec3 ref = std::abs(axis.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(0, 0, 1);
    const glm::vec3 u = glm::normalize(glm::cross(ref, axis)), v = glm::cross(axis, u);
    for (int r = 0; r < rings; ++r) {
      const float t = static_cast<float>(r) / static_cast<float>(rings - 1);
      const glm::vec3 c = a + (e - a) * t;
      const float rad = radii[s] + (radii[s + 1] - radii[s]) * t;
      for (int k = 0; k < sides; ++k) {
        const float phi = two_pi * static_cast<float>(k) / static_cast<float>(sides);
        const glm::vec3 d = u * std::cos(phi) + v * std::sin(phi);
        m.positions.push_back(c + d * rad);
        m.normals.push_back(d);
      }
    }
    for (int r = 0; r + 1 < rings; ++r)
      for (int k = 0; k < sides; ++k) {
        const std::uint32_t i0 = r * sides + k, i1 = r * sides + (k + 1) % sides;
        const std::uint32_t j0 = i0 + sides, j1 = i1 + sides;
        m.triangles.push_back({i0, i1, j0});  // counter-clockwise seen from outside
        m.triangles.push_back({i1, j1, j0});
      }
    auto cap = [&](glm::vec3 centre, glm::vec3 normal, int ring, bool flip) {
      const auto ci = static_cast<std::uint32_t>(m.positions.size());
      m.positions.push_back(centre);
      m.normals.push_back(normal);
      for (int k = 0; k < sides; ++k) {
        const std::uint32_t i0 = ring * sides + k, i1 = ring * sides + (k + 1) % sides;
        if (flip)
          m.triangles.push_back({ci, i1, i0});
        else
          m.triangles.push_back({ci, i0, i1});
      }
    };
    if (s == 0) cap(a, -axis, 0, true);
    if (s + 1 == n) cap(e, axis, rings - 1, false);
    m.colors = {glm::vec3(0.8f, 0.6f, 0.5f), glm::vec3(0.2f, 0.3f, 0.7f)};
    m.face_colors.assign(m.triangles.size(), static_cast<std::uint32_t>(s % 2));
    b.meshes.push_back(std::move(m));
    JointDef j;
    j.name = names[s];
    j.parent = s == 0 ? parent : static_cast<int>(b.joints.size()) - 1;
    j.mesh = static_cast<int>(b.meshes.size()) - 1;
    j.centre = a;
    j.min = glm::vec3(-2.0f);
    j.max = glm::vec3(2.0f);
    b.joints.push_back(j);
  }
}

/// An arm hanging along -y: Shoulder (1.4 m) -> Forearm (elbow, 1.1 m) -> Hand
/// (wrist, 0.85 m), ending at 0.65 m: one closed tube in three segments.
inline BodyModel tube_arm(int sides = 16, int rings = 8) {
  BodyModel b;
  b.name = "arm";
  add_tube_chain(b, -1, {"Left_Shoulder", "Left_Forearm", "Left_Hand"},
                 {{0, 1.4f, 0}, {0, 1.1f, 0}, {0, 0.85f, 0}, {0, 0.65f, 0}}, {0.05f, 0.04f, 0.03f, 0.025f}, sides,
                 rings);
  return b;
}

/// A 19-joint stand-in for the generated man (same joint names and tree order):
/// a spine chain, two arms from the chest and two legs from the hip.
inline BodyModel tube_man(int sides = 20, int rings = 12) {
  BodyModel b;
  b.name = "tubeman";
  add_tube_chain(b, -1, {"Hip", "Abdomen", "Chest", "Neck", "Head"},
                 {{0, 0.9f, 0}, {0, 1.05f, 0}, {0, 1.2f, 0}, {0, 1.45f, 0}, {0, 1.55f, 0}, {0, 1.78f, 0}},
                 {0.16f, 0.14f, 0.15f, 0.06f, 0.09f, 0.05f}, sides, rings);
  for (int side = 0; side < 2; ++side) {
    const float sx = side == 0 ? 1.0f : -1.0f;
    const std::string p = side == 0 ? "Left_" : "Right_";
    add_tube_chain(b, 2, {p + "Collar", p + "Shoulder", p + "Forearm", p + "Hand"},
                   {{0.03f * sx, 1.42f, 0},
                    {0.18f * sx, 1.42f, 0},
                    {0.2f * sx, 1.12f, 0},
                    {0.21f * sx, 0.86f, 0},
                    {0.21f * sx, 0.68f, 0}},
                   {0.04f, 0.05f, 0.045f, 0.035f, 0.03f}, sides, rings);
  }
  for (int side = 0; side < 2; ++side) {
    const float sx = side == 0 ? 1.0f : -1.0f;
    const std::string p = side == 0 ? "Left_" : "Right_";
    add_tube_chain(b, 0, {p + "Thigh", p + "Shin", p + "Foot"},
                   {{0.09f * sx, 0.9f, 0}, {0.1f * sx, 0.5f, 0}, {0.1f * sx, 0.08f, 0}, {0.1f * sx, 0.03f, 0.2f}},
                   {0.08f, 0.055f, 0.045f, 0.03f}, sides, rings);
  }
  // Reorder into depth-first order: Hip, spine..., arms under Chest, legs under Hip
  // are already parents-first, which is all the systems need.
  return b;
}

}  // namespace simhuman::test_bodies
