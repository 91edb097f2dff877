#include "io/posture_file.hpp"

#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "io/joint_file.hpp"
#include "io_test_util.hpp"

namespace simhuman::io {
namespace {

using test::data_path;
using test::TempDir;

Posture parse(const std::string& text, const BodyModel* body = nullptr) { return parse_posture(text, "p.pos", body); }

TEST(PostureFile, ParsesTheFormat) {
  Posture p = parse(
      "# a walking keyframe\r\n\r\nSIMHUMAN-POSTURE 1   # header\r\nNAME walk1\r\n"
      "Hip 0 0 0\r\n  Left_Thigh -0.5 0x0 +.25e1  # comment\r\n\r\n");
  EXPECT_EQ(p.name, "walk1");
  ASSERT_EQ(p.joints.size(), 2u);
  EXPECT_EQ(p.joints[0], (JointAngles{"Hip", {0, 0, 0}}));
  EXPECT_EQ(p.joints[1], (JointAngles{"Left_Thigh", {-0.5f, 0.0f, 2.5f}}));
}

TEST(PostureFile, NameIsOptionalAndJointsMayBeAbsent) {
  Posture p = parse("SIMHUMAN-POSTURE 1\n");
  EXPECT_TRUE(p.name.empty());
  EXPECT_TRUE(p.joints.empty());
}

TEST(PostureFile, WriterFormat) {
  Posture p{"kick", {{"Hip", {0.1f, -0.0f, 3.14159274f}}, {"Left_Shin", {1e-7f, 0, -2}}}};
  EXPECT_EQ(to_posture_text(p), "SIMHUMAN-POSTURE 1\nNAME kick\nHip 0.1 -0 3.1415927\nLeft_Shin 1e-07 0 -2\n");
  Posture unnamed{"", {{"Hip", {0, 0, 0}}}};
  EXPECT_EQ(to_posture_text(unnamed), "SIMHUMAN-POSTURE 1\nHip 0 0 0\n");
}

TEST(PostureFile, RoundTripIsExact) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> angle(-3.5f, 3.5f);
  for (int round = 0; round < 20; ++round) {
    Posture p;
    p.name = "pose_" + std::to_string(round);
    for (int j = 0; j < 30; ++j)
      p.joints.push_back({"joint" + std::to_string(j), {angle(rng), angle(rng) * 1e-6f, angle(rng) * 1e6f}});
    EXPECT_EQ(parse(to_posture_text(p)), p);
  }
}

TEST(PostureFile, WriteAndReadFile) {
  TempDir dir;
  Posture p{"sit", {{"Hip", {0.25f, 0, 0}}, {"Left_Thigh", {-1.5f, 0, 0.125f}}}};
  write_posture(p, dir / "sit.pos");
  EXPECT_EQ(read_posture(dir / "sit.pos"), p);
  // Overwrite: the new content replaces the old one whole.
  p.joints.pop_back();
  write_posture(p, dir / "sit.pos");
  EXPECT_EQ(read_posture(dir / "sit.pos"), p);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);
}

TEST(PostureFile, FailedWriteLeavesTargetAndNoTemporary) {
  TempDir dir;
  Posture p{"x", {{"Hip", {1, 2, 3}}}};
  EXPECT_THROW(write_posture(p, dir / "no_such_dir" / "x.pos"), FileError);
  // An existing non-empty directory in the way: rename fails; nothing else appears.
  std::filesystem::create_directory(dir / "x.pos");
  std::ofstream(dir / "x.pos" / "inside") << "keep";
  EXPECT_THROW(write_posture(p, dir / "x.pos"), FileError);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1u);
  EXPECT_TRUE(std::filesystem::is_directory(dir / "x.pos"));
  // Invalid postures are rejected before anything is written.
  Posture bad{"two words", {}};
  EXPECT_THROW(write_posture(bad, dir / "bad.pos"), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.pos"));
}

TEST(PostureFile, WriterRejectsUnwritablePostures) {
  EXPECT_THROW(to_posture_text(Posture{"", {{"a b", {0, 0, 0}}}}), std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"", {0, 0, 0}}}}), std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"#x", {0, 0, 0}}}}), std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"NAME", {0, 0, 0}}}}), std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"a", {0, 0, 0}}, {"a", {1, 0, 0}}}}), std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"a", {0, std::numeric_limits<float>::infinity(), 0}}}}),
               std::invalid_argument);
  EXPECT_THROW(to_posture_text(Posture{"", {{"a", {std::numeric_limits<float>::quiet_NaN(), 0, 0}}}}),
               std::invalid_argument);
}

TEST(PostureFile, ValidatesJointNamesAgainstABody) {
  BodyModel body = load_body(data_path("man.dat"));
  Posture p = parse("SIMHUMAN-POSTURE 1\nHip 0 0 0\nLeft_Shin 1 0 0\n", &body);
  EXPECT_EQ(p.joints.size(), 2u);
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0 0\nLeft_Foot 1 0 0\n", &body), "p.pos", 3,
                     "expected a joint of body 'man', found unknown joint 'Left_Foot'");
}

TEST(PostureFileErrors, HeaderAndName) {
  EXPECT_PARSE_ERROR(parse("Hip 0 0 0\n"), "p.pos", 1, "expected the header 'SIMHUMAN-POSTURE 1', found 'Hip'");
  EXPECT_PARSE_ERROR(parse(""), "p.pos", 1, "expected the header 'SIMHUMAN-POSTURE 1', found end of file");
  EXPECT_PARSE_ERROR(parse("\nSIMHUMAN-POSTURE 2\n"), "p.pos", 2, "expected format version 1");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE\nHip 0 0 0"), "p.pos", 1,
                     "expected a format version after 'SIMHUMAN-POSTURE', found end of line");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE x\n"), "p.pos", 1, "expected a format version number");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1 extra\n"), "p.pos", 1,
                     "expected end of line after the header, found 'extra'");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nNAME a\nNAME b\n"), "p.pos", 3,
                     "expected one NAME line, found a second one (first at line 2)");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0 0\nNAME b\n"), "p.pos", 3,
                     "expected NAME before the first joint line");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nNAME\nHip 0 0 0\n"), "p.pos", 2,
                     "expected a posture name after NAME, found end of line");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nNAME two words\n"), "p.pos", 2,
                     "expected end of line after the posture name");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nSIMHUMAN-POSTURE 1\n"), "p.pos", 2, "the header appears only once");
}

TEST(PostureFileErrors, JointLines) {
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0 0\nHip 1 1 1\n"), "p.pos", 3,
                     "expected each joint once, found 'Hip' again (first at line 2)");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0\nChest 0 0 0\n"), "p.pos", 2,
                     "p.pos:2:8: expected 3 angles (x y z, radians) after 'Hip', found end of line");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0"), "p.pos", 2, "found end of line");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 0 0 0\n"), "p.pos", 2,
                     "expected end of line after the 3 angles of 'Hip', found '0'");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 abc 0\n"), "p.pos", 2,
                     "expected a number (angle in radians) after 'Hip', found 'abc'");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 0 NaN 0\n"), "p.pos", 2,
                     "expected a finite angle after 'Hip', found 'NaN' (NaN and infinity are not allowed)");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip -inf 0 0\n"), "p.pos", 2,
                     "expected a finite angle after 'Hip', found '-inf'");
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\nHip 1e39 0 0\n"), "p.pos", 2,
                     "within float range after 'Hip', found '1e39'");
  // Commas are not separators in this format.
  EXPECT_PARSE_ERROR(parse("SIMHUMAN-POSTURE 1\n\nHip 0.5,0 0\n"), "p.pos", 3,
                     "expected a number (angle in radians) after 'Hip', found '0.5,0'");
}

}  // namespace
}  // namespace simhuman::io
