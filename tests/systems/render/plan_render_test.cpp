// Tests for the renderer's floor plans (Stage::plan, systems/render/renderer.hpp) and
// the overview camera (camera.hpp): the plan mesh's triangles per wall and obstacle,
// a door drawn as a gap and a wall as wall (seen from above, real EGL renders), exits
// green and fires red-orange on the floor, a sun that lights a 30 m plan's corners
// like its centre, and the overview framing a plan's bounds. No EGL is a failure.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include <glm/gtc/matrix_transform.hpp>

#include "components/floor_plan.hpp"
#include "ecs/world.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/context.hpp"
#include "systems/render/renderer.hpp"

using namespace simhuman;

namespace {

constexpr int W = 320, H = 320;

PlanPolygon rect(float x0, float z0, float x1, float z1) { return {{x0, z0}, {x1, z0}, {x1, z1}, {x0, z1}}; }

// A 10 m x 10 m room split by a wall along z = 0 with a 1 m door in its middle,
// one obstacle, an exit on the east edge.
std::shared_ptr<const FloorPlan> door_plan() {
  auto p = std::make_shared<FloorPlan>();
  p->floor = {rect(-5, -5, 5, 5)};
  p->walls = {{"west", {{-5, 0}, {-0.6f, 0}}, 0.2f}, {"east", {{0.6f, 0}, {5, 0}}, 0.2f}};
  p->doors = {{"door", {-0.5f, 0}, {0.5f, 0}, true}};
  p->obstacles = {{"table", rect(-4, 2, -3, 3)}};
  p->exits = {{"out", {5, 2}, {5, 4}, true}};
  return p;
}

render::Stage plan_stage(std::shared_ptr<const FloorPlan> plan) {
  render::Stage s;
  s.plan = std::move(plan);
  render::Light sun;
  sun.directional = true;
  sun.position = glm::normalize(glm::vec3(0.3f, 1.0f, 0.2f));
  s.lights = {sun};
  s.floor_a = s.floor_b = glm::vec3(0.1f, 0.15f, 0.6f);  // blue floor, grey walls: told apart by hue
  s.plan_wall = glm::vec3(0.9f);
  s.ambient = 0.3f;
  return s;
}

// Looking straight down at the plan's centre from `height` m (x to the right, z down).
render::View top_view(float height, float half) {
  render::View v;
  v.eye = {0, height, 0};
  v.view = glm::lookAt(v.eye, glm::vec3(0), glm::vec3(0, 0, -1));
  v.projection = glm::ortho(-half, half, -half, half, 0.1f, 2 * height);
  return v;
}

glm::vec3 pixel(const render::Image& img, const render::View& v, glm::vec3 world) {
  const glm::vec4 c = v.projection * v.view * glm::vec4(world, 1.0f);
  const int x = static_cast<int>((c.x / c.w * 0.5f + 0.5f) * static_cast<float>(img.width));
  const int y = static_cast<int>((1.0f - (c.y / c.w * 0.5f + 0.5f)) * static_cast<float>(img.height));
  const std::size_t i = 4 * (static_cast<std::size_t>(y) * img.width + x);
  return glm::vec3(img.rgba[i], img.rgba[i + 1], img.rgba[i + 2]) / 255.0f;
}

class PlanRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { gl_ = std::make_unique<render::HeadlessContext>(); }
  static void TearDownTestSuite() { gl_.reset(); }
  static inline std::unique_ptr<render::HeadlessContext> gl_;
};

}  // namespace

TEST(PlanMesh, TrianglesPerWallSegmentAndObstacle) {
  const render::Stage s = plan_stage(door_plan());
  const render::PlanMeshCounts c = render::plan_mesh_counts(s);
  // Two wall segments and one obstacle, each a 4-sided prism: a top of 2 triangles
  // and 4 sides of 2.
  EXPECT_EQ(c.solids, 3u);
  EXPECT_EQ(c.solid_triangles, 3u * (2 + 4 * 2));
  EXPECT_EQ(c.patch_triangles, 2u);  // one exit
  // The floor tiled over the plan's bounds (12 m x 12 m with the margin) in 0.5 m tiles.
  EXPECT_EQ(c.floor_triangles, 2u * 24 * 24);
  // A polyline of three points is two segments.
  auto p = std::make_shared<FloorPlan>(*door_plan());
  p->walls[0].points.push_back({-0.6f, -3});
  EXPECT_EQ(render::plan_mesh_counts(plan_stage(p)).solids, 4u);
}

TEST_F(PlanRenderTest, DoorIsAGapAndWallIsWallSeenFromAbove) {
  render::Renderer r;
  ecs::World w;
  const render::Stage s = plan_stage(door_plan());
  const render::View v = top_view(20, 6);
  const render::Image img = r.render(w, s, v, {}, W, H);
  const glm::vec3 door = pixel(img, v, {0, 0, 0}), wall = pixel(img, v, {-3, 0, 0}), wall2 = pixel(img, v, {3, 0, 0});
  const glm::vec3 floor = pixel(img, v, {0, 0, -2.6f});
  // The door's centre shows the floor (blue), the walls' tops grey.
  EXPECT_GT(door.b, door.r + 0.2f) << door.r << " " << door.g << " " << door.b;
  EXPECT_NEAR(door.b, floor.b, 0.08f);
  EXPECT_LT(std::abs(wall.r - wall.b), 0.05f) << wall.r << " " << wall.g << " " << wall.b;
  EXPECT_GT(wall.r, 0.5f);
  EXPECT_NEAR(wall.r, wall2.r, 0.02f);
  // The obstacle is drawn (wood brown: red over blue).
  const glm::vec3 table = pixel(img, v, {-3.5f, 0, 2.5f});
  EXPECT_GT(table.r, table.b + 0.1f);
  // The exit's patch is green.
  const glm::vec3 exit = pixel(img, v, {4.8f, 0, 3});
  EXPECT_GT(exit.g, exit.r + 0.2f);
  EXPECT_GT(exit.g, exit.b + 0.1f);
}

TEST_F(PlanRenderTest, FireIsARedOrangeDiscGrowingWithItsRadius) {
  render::Renderer r;
  ecs::World w;
  render::Stage s = plan_stage(door_plan());
  const render::View v = top_view(20, 6);
  s.fires = {{{2, -3}, 0.5f}};
  render::Image img = r.render(w, s, v, {}, W, H);
  const glm::vec3 rim_small = pixel(img, v, {3.2f, 0, -3});
  const glm::vec3 heart = pixel(img, v, {2, 0, -3});
  EXPECT_GT(heart.r, heart.b + 0.3f);
  EXPECT_GT(rim_small.b, rim_small.r);  // 1.2 m from the centre: still floor
  s.fires[0].radius = 1.5f;
  img = r.render(w, s, v, {}, W, H);
  const glm::vec3 rim = pixel(img, v, {3.2f, 0, -3});
  EXPECT_GT(rim.r, rim.g);
  EXPECT_GT(rim.r, rim.b + 0.3f);
  // A closed door is a panel across its gap (brown, not the floor's blue).
  s.closed = {{{-0.5f, 0}, {0.5f, 0}, false}};
  img = r.render(w, s, v, {}, W, H);
  const glm::vec3 door = pixel(img, v, {0, 0, 0});
  EXPECT_GT(door.r, door.b) << door.r << " " << door.g << " " << door.b;
}

TEST_F(PlanRenderTest, SunLightsTheCornersOfABigPlanLikeItsCentre) {
  auto p = std::make_shared<FloorPlan>();
  p->floor = {rect(-15, -10, 15, 10)};
  render::Stage s = plan_stage(p);
  s.floor_a = s.floor_b = glm::vec3(0.5f);
  render::Renderer r;
  ecs::World w;
  const render::View v = top_view(30, 16);
  const render::Image img = r.render(w, s, v, {}, W, H);
  const float centre = pixel(img, v, {0, 0, 0}).r, corner = pixel(img, v, {14, 0, 9}).r;
  EXPECT_GT(centre, 0.3f);
  EXPECT_NEAR(corner, centre, 0.02f);
}

TEST(OverviewCamera, FramesThePlanBounds) {
  const glm::vec3 lo(-16, 0, -11), hi(16, 2.6f, 11);
  for (const float aspect : {16.0f / 9.0f, 1.0f, 0.6f}) {
    const render::OrbitCamera c = render::overview_camera(lo, hi, aspect);
    const render::View v = render::orbit_view(c, c.target, aspect);
    float most = 0;
    for (int i = 0; i < 8; ++i) {
      const glm::vec4 q = v.projection * v.view *
                          glm::vec4(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z, 1.0f);
      ASSERT_GT(q.w, 0);
      EXPECT_LE(std::abs(q.x / q.w), 0.951f);
      EXPECT_LE(std::abs(q.y / q.w), 0.951f);
      most = std::max({most, std::abs(q.x / q.w), std::abs(q.y / q.w)});
    }
    EXPECT_GT(most, 0.9f) << "the plan fills the image, aspect " << aspect;
    EXPECT_GT(v.eye.y, hi.y);  // from above
  }
}
