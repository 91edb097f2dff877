// Tests for app/viewer.hpp: every key and menu action as a plain function, on a
// scene of tube-bodied humans (which cannot walk: they just stand) and on the
// shipped room (data/scenes/room.json: the man and the woman, who walk, act and
// play catch), and smoke tests of `simhuman view` in a virtual X server (xvfb-run).
#include "app/viewer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <stdlib.h>

#include "../systems/tube_body.hpp"
#include "components/agent.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/physics.hpp"
#include "components/transform.hpp"
#include "components/walk.hpp"
#include "io/joint_file.hpp"
#include "systems/spawn.hpp"

using namespace simhuman;
namespace fs = std::filesystem;

namespace {

class ViewerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // So a tube human is not an actor because of its body, not for want of postures.
    ::setenv("SIMHUMAN_DATA", SIMHUMAN_SOURCE_DIR "/data", 0);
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

/// The shipped room: the man (human 0, at z = −1.6 facing +Z) and the woman.
class ViewerRoomTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The postures the humans walk and act with come from app::data_dir(); this
    // test compiles render_scene.cpp without the CLI's built-in path to data/.
    ::setenv("SIMHUMAN_DATA", SIMHUMAN_SOURCE_DIR "/data", 0);
    v_ = app::make_viewer(fs::path(SIMHUMAN_SOURCE_DIR) / "data" / "scenes" / "room.json");
    ASSERT_EQ(v_.scene.humans.size(), 2u);
    ASSERT_TRUE(app::is_actor(v_, 0)) << v_.not_actor[0];
    ASSERT_TRUE(app::is_actor(v_, 1)) << v_.not_actor[1];
  }
  ecs::World& w() { return *v_.scene.world; }
  ecs::Entity man() { return v_.scene.humans[0]; }
  RootTransform root() { return w().get<RootTransform>(man()); }
  /// Frames of 1/30 s, as a 30 fps window would feed them.
  void run(double seconds) {
    for (int i = 0, n = static_cast<int>(std::lround(seconds * 30)); i < n; ++i) app::tick(v_, 1.0 / 30);
  }
  static glm::vec3 facing(float heading) { return {std::sin(heading), 0.0f, std::cos(heading)}; }
  /// The body's right (−X in model space) in the world.
  static glm::vec3 right_of(float heading) { return {-std::cos(heading), 0.0f, std::sin(heading)}; }
  static float angle_between(float a, float b) {
    return static_cast<float>(std::remainder(static_cast<double>(a) - b, 2 * 3.14159265358979));
  }
  app::Viewer v_;
};

}  // namespace

TEST_F(ViewerTest, KeysRotateTheActivePartWithinItsLimits) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  ASSERT_EQ(v.scene.humans.size(), 2u);
  app::set_active_part(v, 7);  // Left_Forearm in the tube man's order
  EXPECT_EQ(app::active_part_name(v), "Left_Forearm");
  const glm::mat4 before =
      v.scene.world->get<JointTransform>(v.scene.world->get<Person>(v.scene.humans[0]).joints[8]).world;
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

TEST_F(ViewerTest, AnimationMovesBallsAndTubeHumansJustStand) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  EXPECT_FALSE(app::is_actor(v, 0)) << "the tube body's legs cannot make a stride";
  const double y0 = v.scene.world->get<BallState>(v.scene.balls[0]).position.y;
  app::tick(v, 0.1);
  EXPECT_EQ(v.scene.world->get<BallState>(v.scene.balls[0]).position.y, y0) << "stopped: nothing moves";
  app::toggle_animation(v);
  EXPECT_TRUE(v.animating);
  for (int i = 0; i < 10; ++i) app::tick(v, 1.0 / 30);
  EXPECT_LT(v.scene.world->get<BallState>(v.scene.balls[0]).position.y, y0) << "the ball falls";
  const glm::vec3 at = v.scene.world->get<RootTransform>(v.scene.humans[0]).translation;
  EXPECT_FALSE(app::key_down(v, app::ViewerKey::up, false));
  EXPECT_NE(v.message.find("cannot walk"), std::string::npos) << v.message;
  app::key_up(v, app::ViewerKey::up, false);
  for (int i = 0; i < 30; ++i) app::tick(v, 1.0 / 30);
  EXPECT_EQ(v.scene.world->get<RootTransform>(v.scene.humans[0]).translation, at) << "it just stands";
  app::toggle_animation(v);
  EXPECT_FALSE(v.animating);
}

TEST_F(ViewerRoomTest, StoppedAnimationMovesNothingAndWalkingMovesTheLimbs) {
  const auto names = app::part_names(v_);
  app::set_active_part(v_, static_cast<int>(std::find(names.begin(), names.end(), "Left_Thigh") - names.begin()));
  ASSERT_EQ(app::active_part_name(v_), "Left_Thigh");
  const Joint& thigh = w().get<Joint>(systems::find_joint(w(), man(), "Left_Thigh"));
  const glm::vec3 thigh0 = thigh.angles;
  const double y0 = w().get<BallState>(v_.scene.balls[0]).position.y;
  app::tick(v_, 0.5);
  EXPECT_EQ(w().get<BallState>(v_.scene.balls[0]).position.y, y0) << "stopped: nothing moves";
  EXPECT_EQ(thigh.angles, thigh0);
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::up, false));
  EXPECT_TRUE(v_.animating) << "a walking key starts the animation";
  float swing_min = thigh0.x, swing_max = thigh0.x;
  for (int i = 0; i < 30; ++i) {
    app::tick(v_, 1.0 / 30);
    swing_min = std::min(swing_min, thigh.angles.x);
    swing_max = std::max(swing_max, thigh.angles.x);
  }
  EXPECT_GT(swing_max - swing_min, 0.2f) << "the thigh swings while walking";
  EXPECT_LT(w().get<BallState>(v_.scene.balls[0]).position.y, y0) << "the ball falls meanwhile";
  EXPECT_NE(app::status_line(v_, 30).find("forward"), std::string::npos) << app::status_line(v_, 30);
}

TEST_F(ViewerRoomTest, UpWalksForwardsUntilReleasedAndDownBackwards) {
  const RootTransform r0 = root();
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::up, false));
  run(2.0);
  const float forwards = glm::dot(root().translation - r0.translation, facing(r0.heading));
  EXPECT_GT(forwards, 0.5f) << "metres along the heading in 2 s";
  EXPECT_NEAR(angle_between(root().heading, r0.heading), 0.0f, 0.02f) << "straight ahead";
  app::key_up(v_, app::ViewerKey::up, false);
  run(1.5);
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary) << "stopped after the key went up";
  const glm::vec3 stopped = root().translation;
  run(1.0);
  EXPECT_LT(glm::length(root().translation - stopped), 1e-4f) << "and stays put";

  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::down, false));
  run(2.0);
  const float backwards = glm::dot(root().translation - stopped, facing(r0.heading));
  EXPECT_LT(backwards, -0.3f) << "metres along the heading in 2 s";
  app::key_up(v_, app::ViewerKey::up, false);
  run(0.5);
  EXPECT_NE(v_.sim->walk_state(man()), WalkState::stationary) << "releasing Up does not stop walking backwards";
  app::key_up(v_, app::ViewerKey::down, false);
  run(1.5);
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary);
}

TEST_F(ViewerRoomTest, WalkingIntoAWallStopsBeforeIt) {
  // The man walks backwards from z = -1.6 towards the wall at z = -4 with Down held.
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::down, false));
  float nearest = 1e9f;
  for (int i = 0; i < 8 * 30; ++i) {
    run(1.0 / 30);
    nearest = std::min(nearest, root().translation.z + 4.0f);
  }
  EXPECT_GT(nearest, 0.2f) << "metres from the wall at the closest";
  EXPECT_LT(nearest, 1.2f) << "but he did walk up to it";
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary);
  EXPECT_EQ(v_.message, "stopped at the wall");
}

TEST_F(ViewerRoomTest, LeftAndRightTurnByFortyFiveDegrees) {
  const float h0 = root().heading;
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::left, false));
  app::key_up(v_, app::ViewerKey::left, false);  // a turn is one press: releasing does not cut it short
  run(2.0);
  EXPECT_NEAR(angle_between(root().heading, h0), 3.14159265f / 4, 3.14159265f / 180) << "+45° is to the left";
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary);
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::right, false));
  app::key_up(v_, app::ViewerKey::right, false);
  run(2.0);
  EXPECT_NEAR(angle_between(root().heading, h0), 0.0f, 3.14159265f / 180) << "and back";
}

TEST_F(ViewerRoomTest, ShiftArrowsStepSideways) {
  // The room's man stands mid-stride (walk1): his first step of any kind also brings
  // his feet together, so straightness is checked on the second side step.
  const RootTransform r0 = root();
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::right, true));
  EXPECT_EQ(w().get<Walker>(man()).command, WalkCommand::side_right);
  run(1.5);
  EXPECT_GT(glm::dot(root().translation - r0.translation, right_of(r0.heading)), 0.1f) << "metres to the body's right";
  EXPECT_NEAR(angle_between(root().heading, r0.heading), 0.0f, 0.02f);
  app::key_up(v_, app::ViewerKey::right, false);  // Shift let go first: the side step still stops
  EXPECT_EQ(w().get<Walker>(man()).command, WalkCommand::stop);
  run(1.5);
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary);

  const glm::vec3 there = root().translation;
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::left, true));
  run(1.5);
  app::key_up(v_, app::ViewerKey::left, true);
  run(1.5);
  EXPECT_EQ(v_.sim->walk_state(man()), WalkState::stationary);
  const glm::vec3 moved = root().translation - there;
  EXPECT_GT(glm::dot(moved, -right_of(r0.heading)), 0.1f) << "metres to the body's left";
  EXPECT_LT(std::abs(glm::dot(moved, facing(r0.heading))), 0.05f) << "metres forwards or backwards";
  EXPECT_NEAR(angle_between(root().heading, r0.heading), 0.0f, 0.02f);
}

TEST_F(ViewerRoomTest, SpaceGraspsTheBallWithinReachAndDropsIt) {
  const ecs::Entity ball = v_.scene.balls[0];
  EXPECT_FALSE(app::key_down(v_, app::ViewerKey::space, false)) << "the ball starts 1.6 m away";
  EXPECT_NE(v_.message.find("out of reach"), std::string::npos) << v_.message;
  const glm::vec3 hand = v_.sim->hand_position(man(), Side::left);
  BallState& b = w().get<BallState>(ball);
  b.position = glm::dvec3(hand) + glm::dvec3(0.05, 0.0, 0.05);
  b.velocity = glm::dvec3(0.0);
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::space, false)) << v_.message;
  EXPECT_NE(v_.message.find("left hand"), std::string::npos) << v_.message;
  ASSERT_NE(w().try_get<Grasped>(ball), nullptr);
  run(0.5);
  const glm::vec3 held(w().get<BallState>(ball).position);
  EXPECT_LT(glm::length(held - v_.sim->hand_position(man(), Side::left)), 0.25f) << "the ball stays in the hand";
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::space, false)) << v_.message;
  EXPECT_EQ(w().try_get<Grasped>(ball), nullptr);
  run(1.5);
  const double r = w().get<RigidBall>(ball).radius;
  EXPECT_LT(w().get<BallState>(ball).position.y, r + 0.05) << "dropped, it lies on the floor";
}

TEST_F(ViewerRoomTest, CKicksTheBallAtTheRightFoot) {
  const ecs::Entity ball = v_.scene.balls[0];
  const RootTransform r = root();
  BallState& b = w().get<BallState>(ball);
  b.position = glm::dvec3(r.translation + 0.12f * right_of(r.heading) + 0.3f * facing(r.heading)) +
               glm::dvec3(0.0, w().get<RigidBall>(ball).radius, 0.0);
  b.velocity = glm::dvec3(0.0);
  const glm::dvec3 p0 = b.position;
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::c, false)) << v_.message;
  EXPECT_TRUE(v_.animating);
  bool kicking = false;
  for (int i = 0; i < 60 && !kicking; ++i) {
    app::tick(v_, 1.0 / 30);
    const Agent* a = w().try_get<Agent>(man());
    kicking = a && a->task == AgentTask::kicking;
  }
  EXPECT_TRUE(kicking) << "the agent plays the kick clip";
  run(2.0);
  EXPECT_GE(w().resource<PlayStats>().kicks, 1u);
  EXPECT_GT(glm::length(w().get<BallState>(ball).position - p0), 0.3) << "metres the kicked ball went";
  EXPECT_EQ(w().try_get<Agent>(man()), nullptr) << "an agent for one kick only: the keys have him again";
  const RootTransform r1 = root();
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::up, false));
  run(1.5);
  EXPECT_GT(glm::dot(root().translation - r1.translation, facing(r1.heading)), 0.3f) << "he walks again";
}

TEST_F(ViewerRoomTest, WalkingKeysTakeAPlayerOverAndBGivesItBack) {
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::b, false)) << v_.message;
  run(0.5);
  const glm::vec3 home = w().get<Agent>(man()).home;
  const RootTransform r0 = root();
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::up, false));
  EXPECT_EQ(w().try_get<Agent>(man()), nullptr) << "the keys take over";
  EXPECT_TRUE(v_.parked[0].has_value());
  EXPECT_NE(v_.message.find("take over"), std::string::npos) << v_.message;
  EXPECT_NE(w().try_get<Agent>(v_.scene.humans[1]), nullptr) << "the woman plays on";
  run(1.5);
  EXPECT_GT(glm::dot(root().translation - r0.translation, facing(r0.heading)), 0.3f)
      << "he walks where the keys say, not after the ball";
  app::key_up(v_, app::ViewerKey::up, false);
  run(1.0);
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::b, false)) << v_.message;
  ASSERT_NE(w().try_get<Agent>(man()), nullptr) << "B gives the agent back";
  EXPECT_EQ(w().get<Agent>(man()).home, home) << "with the home it had";
  EXPECT_EQ(w().get<Agent>(man()).partner, v_.scene.humans[1]);
  EXPECT_FALSE(v_.parked[0].has_value());
}

TEST_F(ViewerRoomTest, BSendsTheActiveHumanAfterTheBall) {
  ASSERT_TRUE(app::key_down(v_, app::ViewerKey::b, false)) << v_.message;
  EXPECT_TRUE(v_.playing_catch);
  bool chasing = false;
  for (int i = 0; i < 30 && !chasing; ++i) {
    app::tick(v_, 1.0 / 30);
    chasing = w().get<Agent>(man()).task == AgentTask::chase;
  }
  EXPECT_TRUE(chasing);
  EXPECT_EQ(w().get<BallPlay>(v_.scene.balls[0]).chaser, man());
}

TEST_F(ViewerRoomTest, DemoPlaysCatchAndTheCameraFollowsTheBall) {
  app::start_demo(v_);
  EXPECT_TRUE(v_.demo);
  EXPECT_TRUE(v_.animating);
  EXPECT_EQ(v_.scene.mode, render::CameraMode::trace);
  bool followed_chaser = false;
  std::uint64_t throws = 0;
  for (int i = 0; i < 30 * 30 && throws == 0; ++i) {
    app::tick(v_, 1.0 / 30);
    const BallPlay& play = w().get<BallPlay>(v_.scene.balls[0]);
    if (!play.chaser.is_null()) {
      followed_chaser = followed_chaser || v_.scene.humans[v_.followed_human] == play.chaser;
      EXPECT_EQ(v_.scene.humans[v_.followed_human], play.chaser);
    }
    throws = w().resource<PlayStats>().throws;
  }
  EXPECT_GE(throws, 1u) << "a throw within 30 s";
  EXPECT_TRUE(followed_chaser);
  ASSERT_GE(v_.followed_human, 0);
  const glm::vec3 centre = *render::human_centre(w(), v_.scene.humans[v_.followed_human]);
  EXPECT_LT(glm::length(app::current_view(v_, 1.5f).eye - centre), v_.scene.camera.distance + 0.5f)
      << "the Trace camera orbits the human after the ball";
  EXPECT_NE(app::status_line(v_, 30).find("throws"), std::string::npos);
  EXPECT_NE(app::about_text().find("Shift"), std::string::npos);
}

TEST_F(ViewerTest, DemoNeedsTwoActors) {
  app::Viewer v = app::make_viewer(dir_ / "scene.json");
  EXPECT_THROW(app::start_demo(v), std::runtime_error);
  EXPECT_FALSE(app::key_down(v, app::ViewerKey::b, false));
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
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null 2>&1"), 0)
      << "xvfb-run missing (Debian xvfb, scripts/deps.sh)";
  const fs::path png = dir_ / "view.png";
  // Leak checking is off for the child only: Mesa's GLX driver leaks a little when
  // glfwTerminate unloads it (the viewer's own code is leak-checked in-process above).
  const std::string cmd = "ASAN_OPTIONS=detect_leaks=0 xvfb-run -a -s '-screen 0 800x600x24' " +
                          std::string(SIMHUMAN_EXE) + " view '" + (dir_ / "scene.json").string() +
                          "' --frames 3 --width 400 --height 300 --screenshot '" + png.string() + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 2000u);
}

TEST(ViewerSmoke, DemoUnderXvfb) {
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null 2>&1"), 0)
      << "xvfb-run missing (Debian xvfb, scripts/deps.sh)";
  const fs::path png = fs::temp_directory_path() / ("simhuman_viewer_demo_" + std::to_string(::getpid()) + ".png");
  const std::string cmd = "ASAN_OPTIONS=detect_leaks=0 xvfb-run -a -s '-screen 0 800x600x24' " +
                          std::string(SIMHUMAN_EXE) + " view '" +
                          (fs::path(SIMHUMAN_SOURCE_DIR) / "data" / "scenes" / "room.json").string() +
                          "' --demo --frames 5 --width 400 --height 300 --screenshot '" + png.string() +
                          "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 2000u);
  fs::remove(png);
}
