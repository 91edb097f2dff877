// Tests for io/scene.hpp: the documented scene format, defaults, path resolution,
// and errors that name the file, line and column of the offending value.
#include "io/scene.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "io/model_file.hpp"
#include "io/text_scanner.hpp"

using namespace simhuman;
using namespace simhuman::io;

namespace {
void expect_error(std::string_view text, int line, const std::string& fragment) {
  try {
    parse_scene(text, "bad.json");
    ADD_FAILURE() << "expected an error containing '" << fragment << "'";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "bad.json");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Scene, ParsesEverySectionAndResolvesPaths) {
  const Scene s = parse_scene(R"({
    "room": {"half_x": 5, "half_z": 3.5, "height": 3, "restitution": 0.8},
    "physics": {"gravity": [0, -9.8, 0], "air_density": 1.2},
    "humans": [{"model": "../man.dat", "name": "adam", "position": [0, 0, -2], "heading": 3.14159,
                "posture": "../postures/rest.pos"},
               {"model": "/abs/woman.wrl"}],
    "balls": [{"position": [0, 1.5, 0], "velocity": [1, 2, 3], "restitution": 0.7}],
    "lights": [{"position": [1, 2.5, 0], "color": [1, 0.9, 0.8], "intensity": 2}],
    "camera": {"mode": "trace", "distance": 5}
  })",
                              "room.json", "/data/scenes");
  EXPECT_EQ(s.room.half_x, 5);
  EXPECT_EQ(s.room.half_z, 3.5);
  EXPECT_EQ(s.room.restitution, 0.8);
  EXPECT_EQ(s.physics.gravity.y, -9.8);
  EXPECT_EQ(s.physics.air_density, 1.2);
  ASSERT_EQ(s.humans.size(), 2u);
  EXPECT_EQ(s.humans[0].model, std::filesystem::path("/data/scenes/../man.dat"));
  EXPECT_EQ(s.humans[0].name, "adam");
  EXPECT_FLOAT_EQ(s.humans[0].heading, 3.14159f);
  EXPECT_EQ(s.humans[0].posture, std::filesystem::path("/data/scenes/../postures/rest.pos"));
  EXPECT_EQ(s.humans[1].model, std::filesystem::path("/abs/woman.wrl"));
  EXPECT_EQ(s.humans[1].name, "human1");
  EXPECT_TRUE(s.humans[1].posture.empty());
  ASSERT_EQ(s.balls.size(), 1u);
  EXPECT_EQ(s.balls[0].velocity, glm::dvec3(1, 2, 3));
  EXPECT_EQ(s.balls[0].radius, 0.11) << "defaults fill what is not given";
  EXPECT_EQ(s.balls[0].restitution, 0.7);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].intensity, 2);
  EXPECT_EQ(s.camera.mode, "trace");
  EXPECT_EQ(s.camera.distance, 5);
}

TEST(Scene, EmptyObjectIsAnEmptyDefaultRoom) {
  const Scene s = parse_scene("{}", "empty.json");
  EXPECT_TRUE(s.humans.empty());
  EXPECT_EQ(s.room.half_x, 4);
  EXPECT_EQ(s.camera.mode, "standard");
}

TEST(Scene, ErrorsPointAtTheValue) {
  expect_error("{\n  \"balls\": [\n    {\"radius\": -1}\n  ]\n}", 3,
               "balls[0].radius: expected a number in [0.001, 10]");
  expect_error("{\n\"room\": {\"half_x\": 4},\n\"humnas\": []\n}", 3, "unknown key 'humnas'");
  expect_error("{\"humans\": [{\"name\": \"x\"}]}", 1, "needs a \"model\"");
  expect_error("{\n\"humans\": [\n{\"model\": \"m.dat\", \"position\": [0, 0]}]}", 3, "array of three numbers");
  expect_error("{\"camera\": {\"mode\": \"orbit\"}}", 1, "standard, trace, eye, debug");
  expect_error("{\n\"balls\": [{\"position\": [0, 0.01, 0]}]}", 2, "inside the room");
  expect_error("{\"room\": 3}", 1, "expected an object, found a number");
  expect_error("{\n\"humans\": [{\"model\": \"m.dat\", \"position\": [99, 0, 0]}]}", 2, "inside the room");
}

TEST(Scene, SyntaxErrorsGiveLineAndColumn) {
  expect_error("{\n  \"room\": {\"half_x\": 4,}\n}", 2, "invalid JSON");
  expect_error("{\"balls\": [", 1, "invalid JSON");
  expect_error("", 1, "invalid JSON");
  expect_error("{\n  \"balls\": [{\"radius\": 1e400}]\n}", 2, "invalid JSON value");  // overflows a double
}

TEST(Scene, UnreadableFileIsAFileError) { EXPECT_THROW(read_scene("/nonexistent/scene.json"), FileError); }

// A file the scene names is opened by whoever builds the scene (io::load_model, a
// renderer's loader); rethrow_in_scene puts the scene file, the line and column and
// the field in front of that loader's error.
TEST(Scene, MissingModelErrorNamesTheSceneFileAndField) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("simhuman-scene-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "x.json";
  std::ofstream(file) << "{\n  \"humans\": [\n    {\"name\": \"a\",\n     \"model\": \"nope.dat\"}\n  ]\n}\n";
  const Scene s = read_scene(file);
  ASSERT_EQ(s.humans.size(), 1u);
  EXPECT_EQ(s.humans[0].model_field.name, "humans[0].model");
  EXPECT_EQ(s.humans[0].model_field.line, 4);
  EXPECT_EQ(s.humans[0].model_field.column, 15);
  try {
    try {
      (void)load_model(s.humans[0].model);
    } catch (...) {
      rethrow_in_scene(s.humans[0].model_field);
    }
    ADD_FAILURE() << "expected a FileError";
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(file.string() + ":4:15: humans[0].model: cannot open '", 0), 0u) << what;
    EXPECT_NE(what.find("nope.dat"), std::string::npos) << what;
  }
  // A model that does not parse: a ParseError at the scene's field, the model's own
  // error (its file and line) in the message.
  std::ofstream(dir / "nope.dat") << "MESH nope.wrl\nNODE Hip\n";
  try {
    try {
      (void)load_model(s.humans[0].model);
    } catch (...) {
      rethrow_in_scene(s.humans[0].model_field);
    }
    ADD_FAILURE() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_EQ(e.line(), 4);
    EXPECT_NE(e.message().find("humans[0].model: "), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("nope.dat:"), std::string::npos) << e.what();
  }
  // A posture is named the same way; an unnamed field passes errors unchanged.
  const Scene p = parse_scene("{\"humans\": [{\"model\": \"m.dat\",\n \"posture\": \"p.pos\"}]}", "p.json", dir);
  EXPECT_EQ(p.humans[0].posture_field.where(), "p.json:2:13: humans[0].posture");
  try {
    try {
      throw std::runtime_error("boom");
    } catch (...) {
      rethrow_in_scene(SceneField{});
    }
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "boom");
  }
  fs::remove_all(dir);
}
