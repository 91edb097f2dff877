// Tests for app/viewer.hpp: every key and menu action as a plain function, and a
// smoke test of `simhuman view` in a virtual X server (xvfb-run).
#include "app/viewer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "../systems/tube_body.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/physics.hpp"
#include "components/transform.hpp"
#include "io/joint_file.hpp"

using namespace simhuman;
namespace fs = std::filesystem;

namespace {

class ViewerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("simhuman_viewer_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    io::save_body(test_bodies::tube_man(), dir_ / "tube.dat");
    std::ofstream(dir_ / "scene.json") << R"({ "humans": [ { "model": "tube.dat", "position": [0, 0, -1] },
                                                         { "model": "tube.dat", "position": [0, 0, 1], "heading": 3.14159 } ],
                                              "balls": [ { "position": [0.3, 1.5, 0] } ],
                                              "camera": { "mode": "standard", "distance": 5 } })";
  }
  void TearDown() override { fs::remove_all(dir_); }
  Joint& active(app::Viewer& v) {
    const Person& p = v.scene.world->get<Person>(v.scene.humans[v.active_human]);
    return v.scene.world->get<Joint>(p.joints[v.active_joint]);
  }
  fs::path dir_;
};

}  // namespace

TEST_F(ViewerTest, KeysRotateTheActivePartWithinItsLimits) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  ASSERT_EQ(v.scene.humans.size(), 2u);
  app::set_active_part(v, 7);  // Left_Forearm in the tube man's order
  EXPECT_EQ(app::active_part_name(v), "Left_Forearm");
  const glm::mat4 before = v.scene.world->get<JointTransform>(v.scene.world->get<Person>(v.scene.humans[0]).joints[8]).world;
  EXPECT_TRUE(app::handle_key(v, 'w'));
  EXPECT_FLOAT_EQ(active(v).angles.x, v.key_step);
  EXPECT_NE(v.scene.world->get<JointTransform>(v.scene.world->get<Person>(v.scene.humans[0]).joints[8]).world, before)
      << "the hand below moves with the forearm";
  app::handle_key(v, 'Q');
  app::handle_key(v, 'q');
  EXPECT_FLOAT_EQ(active(v).angles.x, -v.key_step);
  app::handle_key(v, 's');
  EXPECT_FLOAT_EQ(active(v).angles.y, v.key_step);
  app::handle_key(v, 'a');
  app::handle_key(v, 'x');
  EXPECT_FLOAT_EQ(active(v).angles.z, v.key_step);
  app::handle_key(v, 'z');
  EXPECT_FALSE(app::handle_key(v, 'k'));
  for (int i = 0; i < 100; ++i) app::handle_key(v, 'w');
  EXPECT_EQ(active(v).angles.x, active(v).max.x) << "stops at the limit";
  EXPECT_FALSE(app::rotate_active(v, 0, +1));
  EXPECT_NE(v.message.find("limit"), std::string::npos);
}

TEST_F(ViewerTest, ChangeActiveMouseAndCameraModes) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  EXPECT_EQ(app::part_names(v).size(), 19u);
  EXPECT_THROW(app::set_active_part(v, 19), std::out_of_range);
  app::set_active_human(v, 1);
  EXPECT_EQ(v.active_human, 1);
  const float yaw = v.scene.camera.yaw, dist = v.scene.camera.distance;
  app::drag(v, 50, 0, 0);
  EXPECT_NE(v.scene.camera.yaw, yaw);
  app::drag(v, 0, 40, 1);
  EXPECT_GT(v.scene.camera.distance, dist) << "dragging down with the right button zooms out";
  const float d2 = v.scene.camera.distance;
  app::scroll(v, 2);
  EXPECT_LT(v.scene.camera.distance, d2);
  app::set_camera_mode(v, render::CameraMode::debug);
  EXPECT_TRUE(app::current_view(v, 1.5f).show_cylinders);
  app::set_camera_mode(v, render::CameraMode::eye);
  EXPECT_GT(app::current_view(v, 1.5f).eye.y, 1.4f);
  const std::string line = app::status_line(v, 59.5);
  EXPECT_NE(line.find("59.5 fps"), std::string::npos);
  EXPECT_NE(line.find("eye"), std::string::npos);
  EXPECT_NE(line.find("active: Hip"), std::string::npos);
  EXPECT_NE(app::about_text().find("Simulated Human"), std::string::npos);
}

TEST_F(ViewerTest, ExportAndImportPosture) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  app::set_active_part(v, 3);
  app::handle_key(v, 'w');
  app::handle_key(v, 'x');
  const glm::vec3 posed = active(v).angles;
  app::export_posture(v, dir_ / "mine.pos");
  ASSERT_TRUE(fs::exists(dir_ / "mine.pos"));
  active(v).angles = glm::vec3(0);
  app::import_posture(v, dir_ / "mine.pos");
  EXPECT_EQ(active(v).angles, posed);
  EXPECT_THROW(app::import_posture(v, dir_ / "missing.pos"), std::exception);
}

TEST_F(ViewerTest, AnimationMovesLimbsAndBalls) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  const double y0 = v.scene.world->get<BallState>(v.scene.balls[0]).position.y;
  app::tick(v, 0.1);
  EXPECT_EQ(v.scene.world->get<BallState>(v.scene.balls[0]).position.y, y0) << "stopped: nothing moves";
  app::toggle_animation(v);
  EXPECT_TRUE(v.animating);
  for (int i = 0; i < 10; ++i) app::tick(v, 1.0 / 30);
  EXPECT_LT(v.scene.world->get<BallState>(v.scene.balls[0]).position.y, y0);
  const auto names = app::part_names(v);
  app::set_active_part(v, static_cast<int>(std::find(names.begin(), names.end(), "Left_Thigh") - names.begin()));
  EXPECT_EQ(app::active_part_name(v), "Left_Thigh");
  EXPECT_NE(active(v).angles.x, 0.0f);
  app::toggle_animation(v);
  EXPECT_FALSE(v.animating);
}

TEST_F(ViewerTest, BallKeysThrowAndDropTheBall) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  ASSERT_FALSE(v.scene.balls.empty());
  auto ball = [&]() -> BallState& { return v.scene.world->get<BallState>(v.scene.balls[0]); };
  EXPECT_TRUE(app::handle_key(v, '/'));
  EXPECT_NEAR(ball().position.y, 1.5 + v.scene.world->get<RigidBall>(v.scene.balls[0]).radius, 1e-9);
  EXPECT_EQ(ball().velocity, glm::dvec3(0.0));
  EXPECT_TRUE(app::handle_key(v, '\''));
  EXPECT_TRUE(v.animating) << "throwing starts the animation";
  const double y0 = ball().position.y;
  for (int i = 0; i < 6; ++i) app::tick(v, 1.0 / 30);
  EXPECT_GT(ball().position.y, y0) << "the ball rises after the throw";
}

TEST_F(ViewerTest, OpenReplacesTheScene) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  app::open_file(v, dir_ / "tube.dat");
  EXPECT_EQ(v.scene.humans.size(), 1u);
  EXPECT_EQ(v.scene.mode, render::CameraMode::trace);
  EXPECT_THROW(app::open_file(v, dir_ / "nothing.dat"), std::exception);
  EXPECT_EQ(v.scene.humans.size(), 1u) << "a failed open keeps what was shown";
}

TEST_F(ViewerTest, SmokeUnderXvfb) {
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null 2>&1"), 0) << "xvfb-run missing (Debian xvfb, scripts/deps.sh)";
  const fs::path png = dir_ / "view.png";
  // Leak checking is off for the child only: Mesa's GLX driver leaks a little when
  // glfwTerminate unloads it (the viewer's own code is leak-checked in-process above).
  const std::string cmd = "ASAN_OPTIONS=detect_leaks=0 xvfb-run -a -s '-screen 0 800x600x24' " + std::string(SIMHUMAN_EXE) + " view '" +
                          (dir_ / "scene.json").string() + "' --frames 3 --width 400 --height 300 --screenshot '" +
                          png.string() + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 2000u);
}
