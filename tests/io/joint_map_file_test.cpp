// Tests for io/joint_map_file.hpp: reading, writing back, and located errors.
#include "io/joint_map_file.hpp"

#include <gtest/gtest.h>

#include "io/joint_file.hpp"
#include "io_test_util.hpp"

namespace simhuman::io {
namespace {

const std::string kMap =
    "SIMHUMAN-JOINTMAP 1\n"                 // 1
    "# body        capture\n"               // 2
    "Hip           pelvis\n"                // 3
    "Left_Thigh    thigh.L  # a comment\n"  // 4
    "Left_Shin     -\n";                    // 5

TEST(JointMap, ReadsPairsAndWritesThemBack) {
  const auto map = parse_joint_map(kMap, "a.map");
  ASSERT_EQ(map.size(), 3u);
  EXPECT_EQ(map[0], (JointMapEntry{"Hip", "pelvis"}));
  EXPECT_EQ(map[1], (JointMapEntry{"Left_Thigh", "thigh.L"}));
  EXPECT_EQ(map[2], (JointMapEntry{"Left_Shin", ""}));
  EXPECT_EQ(parse_joint_map(to_joint_map_text(map), "b.map"), map);
  test::TempDir dir;
  write_file_atomically(dir / "c.map", to_joint_map_text(map));
  EXPECT_EQ(read_joint_map(dir / "c.map"), map);
  EXPECT_THROW((void)to_joint_map_text({{"two words", "x"}}), std::invalid_argument);
}

TEST(JointMap, BadFilesAreLocated) {
  const std::string f = "bad.map";
  EXPECT_PARSE_ERROR(parse_joint_map("", f), f, 1, "the header 'SIMHUMAN-JOINTMAP 1'");
  EXPECT_PARSE_ERROR(parse_joint_map("SIMHUMAN-JOINTMAP 2\n", f), f, 1, "format version 1");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "Hip other\n", f), f, 6, "'Hip' again (first at line 3)");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "Right_Thigh pelvis\n", f), f, 6, "'pelvis' again (first at line 3)");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "Right_Thigh\n", f), f, 6, "the capture joint (or '-')");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "Right_Thigh a b\n", f), f, 6, "one pair a line");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "- pelvis2\n", f), f, 6, "a body joint's name");
  // With a body and a capture, names must be theirs.
  const BodyModel man = load_body(std::string(SIMHUMAN_SOURCE_DIR) + "/data/man.dat");
  EXPECT_PARSE_ERROR(parse_joint_map(kMap + "Tail x\n", f, &man), f, 6, "unknown joint 'Tail'");
  BvhMotion capture;
  BvhJoint pelvis;
  pelvis.name = "pelvis";
  capture.joints.push_back(pelvis);
  EXPECT_PARSE_ERROR(parse_joint_map(kMap, f, &man, &capture), f, 4,
                     "a joint of the capture, found unknown joint 'thigh.L'");
}

}  // namespace
}  // namespace simhuman::io
