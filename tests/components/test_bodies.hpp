// Small hand-built bodies for tests: boxes stacked along y whose touching faces
// share their four corner vertices, as a continuous skin does at a joint.
#pragma once
#include <string>

#include "components/body_model.hpp"

namespace simhuman::test_bodies {

/// An axis-aligned box mesh from lo to hi (8 vertices, 12 triangles).
inline Mesh box_mesh(std::string name, glm::vec3 lo, glm::vec3 hi) {
  Mesh m;
  m.name = std::move(name);
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  m.normals.assign(8, glm::vec3(0, 1, 0));
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.triangles.push_back({t[0], t[1], t[2]});
  return m;
}

/// Hip (root) -> Abdomen -> Chest, three boxes stacked along y, plus a Left_Thigh
/// hanging from the hip. Abdomen's bottom face coincides with Hip's top face, and
/// Chest's bottom with Abdomen's top: the seams.
inline BodyModel stacked_body() {
  BodyModel b;
  b.name = "stack";
  b.meshes.push_back(box_mesh("Hip", {-0.15f, 0.9f, -0.1f}, {0.15f, 1.0f, 0.1f}));
  b.meshes.push_back(box_mesh("Abdomen", {-0.15f, 1.0f, -0.1f}, {0.15f, 1.2f, 0.1f}));
  b.meshes.push_back(box_mesh("Chest", {-0.15f, 1.2f, -0.1f}, {0.15f, 1.5f, 0.1f}));
  b.meshes.push_back(box_mesh("Left_Thigh", {0.02f, 0.5f, -0.06f}, {0.14f, 0.9f, 0.06f}));
  auto joint = [&](std::string n, int parent, int mesh, glm::vec3 c) {
    JointDef j;
    j.name = std::move(n);
    j.parent = parent;
    j.mesh = mesh;
    j.centre = c;
    j.min = glm::vec3(-1.0f);
    j.max = glm::vec3(1.0f);
    b.joints.push_back(j);
  };
  joint("Hip", -1, 0, {0, 0.95f, 0});
  joint("Abdomen", 0, 1, {0, 1.0f, 0});
  joint("Chest", 1, 2, {0, 1.2f, 0});
  joint("Left_Thigh", 0, 3, {0.08f, 0.9f, 0});
  return b;
}

}  // namespace simhuman::test_bodies
