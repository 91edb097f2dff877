// Tests for components/body_asset.hpp and bounding_cylinder.hpp: cylinder fitting
// (Design §6.1), seam detection for the continuous skin (Design §4.2), joint levels
// of detail, mesh levels of detail, and rejection of inconsistent models.
#include "components/body_asset.hpp"

#include <gtest/gtest.h>

#include "test_bodies.hpp"

using namespace simhuman;
using simhuman::test_bodies::box_mesh;
using simhuman::test_bodies::stacked_body;

TEST(BoundingCylinder, AxisAlongLargestExtentRadiusQuarterOfOthers) {
  const Mesh thigh = box_mesh("t", {0, 0, 0}, {0.12f, 0.40f, 0.16f});
  const BoundingCylinder c = fit_bounding_cylinder(thigh.positions);
  EXPECT_EQ(c.axis, 1);
  EXPECT_FLOAT_EQ(c.length, 0.40f);
  EXPECT_FLOAT_EQ(c.radius, (0.12f + 0.16f) / 4);
  EXPECT_FLOAT_EQ(c.centre.x, 0.06f);
  EXPECT_FLOAT_EQ(c.centre.y, 0.20f);
  EXPECT_FLOAT_EQ(c.centre.z, 0.08f);
  // The dissertation's worked case: an x-aligned cylinder, radius (sy + sz) / 4.
  const Mesh arm = box_mesh("a", {-0.3f, 0, 0}, {0.0f, 0.08f, 0.1f});
  const BoundingCylinder x = fit_bounding_cylinder(arm.positions);
  EXPECT_EQ(x.axis, 0);
  EXPECT_FLOAT_EQ(x.length, 0.3f);
  EXPECT_FLOAT_EQ(x.radius, (0.08f + 0.1f) / 4);
  EXPECT_EQ(fit_bounding_cylinder({}).length, 0.0f);
}

TEST(Seams, ChildVerticesOnTheParentBoundaryLinkToTheParent) {
  const auto a = make_body_asset(stacked_body());
  ASSERT_EQ(a->seams.size(), 4u);
  EXPECT_TRUE(a->seams[0].empty()) << "the root owns its vertices";
  // Abdomen's bottom four corners (y = 1.0) are Hip's top four corners.
  ASSERT_EQ(a->seams[1].size(), 4u);
  for (const SeamLink& l : a->seams[1]) {
    EXPECT_EQ(l.owner_mesh, 0);
    EXPECT_EQ(a->model.meshes[1].positions[l.vertex], a->model.meshes[0].positions[l.owner_vertex]);
    EXPECT_FLOAT_EQ(a->model.meshes[1].positions[l.vertex].y, 1.0f);
  }
  ASSERT_EQ(a->seams[2].size(), 4u);
  for (const SeamLink& l : a->seams[2]) EXPECT_EQ(l.owner_mesh, 1);
  EXPECT_TRUE(a->seams[3].empty()) << "the thigh box does not touch the hip box corners";
}

TEST(Seams, ToleranceDecidesWhatCoincides) {
  BodyModel b = stacked_body();
  for (glm::vec3& p : b.meshes[1].positions)
    if (p.y < 1.01f) p.y += 2e-5f;  // Abdomen's bottom lifted by 20 micrometres
  EXPECT_TRUE(make_body_asset(b)->seams[1].empty()) << "default tolerance is 10 micrometres";
  EXPECT_EQ(make_body_asset(b, {.weld_tolerance = 1e-4f})->seams[1].size(), 4u);
}

TEST(Seams, LinksResolveToTheUltimateOwner) {
  // A Chest whose bottom face is squashed onto the Abdomen's bottom: those vertices
  // coincide with Abdomen seam vertices, which belong to the Hip.
  BodyModel b = stacked_body();
  for (glm::vec3& p : b.meshes[2].positions)
    if (p.y < 1.21f) p.y = 1.0f;
  for (glm::vec3& p : b.meshes[1].positions)
    if (p.y > 1.19f) p.y = 1.0f;
  const auto a = make_body_asset(b);
  ASSERT_FALSE(a->seams[2].empty());
  for (const SeamLink& l : a->seams[2]) EXPECT_EQ(l.owner_mesh, 0) << "resolved through the abdomen to the hip";
}

TEST(JointLod, LevelsFixMoreJointsAndNeverTheRoot) {
  BodyModel b = stacked_body();
  auto add = [&](std::string n, int parent) {
    JointDef j;
    j.name = std::move(n);
    j.parent = parent;
    b.joints.push_back(j);
  };
  add("Left_Collar", 2);
  add("Left_Hand", 4);
  add("Neck", 2);
  add("l_wrist", 2);
  const auto lods = default_joint_lods(b);
  ASSERT_EQ(lods.size(), 3u);
  auto fixed = [&](int level, std::string_view name) { return bool(lods[level][b.find_joint(name)]); };
  for (const auto& j : b.joints) EXPECT_FALSE(fixed(0, j.name)) << j.name;
  EXPECT_TRUE(fixed(1, "Left_Collar"));
  EXPECT_TRUE(fixed(1, "Left_Hand"));
  EXPECT_TRUE(fixed(1, "Neck"));
  EXPECT_TRUE(fixed(1, "l_wrist"));
  EXPECT_FALSE(fixed(1, "Chest"));
  EXPECT_FALSE(fixed(1, "Left_Thigh"));
  EXPECT_TRUE(fixed(2, "Chest"));
  EXPECT_TRUE(fixed(2, "Abdomen"));
  EXPECT_FALSE(fixed(2, "Left_Thigh"));
  EXPECT_FALSE(fixed(2, "Hip"));
}

TEST(BodyAsset, InconsistentModelsAreRejectedWithTheReason) {
  auto expect_error = [](BodyModel b, const std::string& fragment) {
    try {
      make_body_asset(std::move(b));
      ADD_FAILURE() << "expected an error containing '" << fragment << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  BodyModel b = stacked_body();
  b.joints[2].parent = 3;
  expect_error(b, "parents must precede children");
  b = stacked_body();
  b.joints[3].name = "Hip";
  expect_error(b, "two joints are named 'Hip'");
  b = stacked_body();
  b.joints[1].mesh = 9;
  expect_error(b, "mesh index 9");
  b = stacked_body();
  b.joints[1].min.x = 2;
  expect_error(b, "min > max");
  b = stacked_body();
  b.meshes[2].name = "Hip";
  expect_error(b, "two meshes are named 'Hip'");
  b = stacked_body();
  b.joints[2].parent = -1;
  expect_error(b, "second root");
}

TEST(BodyAsset, MeshLevelsOfDetailMustHaveTheBodysJoints) {
  const auto full = make_body_asset(stacked_body());
  BodyModel coarse = stacked_body();
  for (glm::vec3& p : coarse.meshes[3].positions) p.x *= 0.9f;  // other vertices, same joints
  const auto lod = make_body_asset(coarse);
  const auto with = with_mesh_lods(*full, {lod});
  ASSERT_EQ(with->mesh_lods.size(), 1u);
  EXPECT_EQ(with->mesh_lods[0], lod);
  EXPECT_EQ(with->model.joints.size(), full->model.joints.size());
  EXPECT_TRUE(full->mesh_lods.empty()) << "the original is unchanged";
  auto expect_error = [&](BodyModel b, const std::string& fragment) {
    try {
      with_mesh_lods(*full, {make_body_asset(std::move(b))});
      ADD_FAILURE() << "expected an error containing '" << fragment << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  BodyModel moved = stacked_body();
  moved.joints[1].centre.y += 0.01f;
  expect_error(moved, "is not where the body's is");
  BodyModel renamed = stacked_body();
  renamed.joints[2].name = "Elsewhere";
  expect_error(renamed, "joint 2 is 'Elsewhere'");
  BodyModel fewer = stacked_body();
  fewer.joints.pop_back();
  expect_error(fewer, "joints, the body");
  EXPECT_THROW(with_mesh_lods(*full, {with}), std::invalid_argument) << "a level with levels of its own";
  EXPECT_THROW(with_mesh_lods(*full, {nullptr}), std::invalid_argument);
}
