// Tests for io/bvh_file.hpp on the shipped CMU capture (data/mocap/131_01.bvh) and on
// broken files: every error names the file, the line and what was expected.
#include "io/bvh_file.hpp"

#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "io_test_util.hpp"

namespace simhuman::io {
namespace {

using test::has_warning;
using test::TempDir;

std::filesystem::path cmu_path() {
  return std::filesystem::path(SIMHUMAN_SOURCE_DIR) / "data" / "mocap" / "131_01.bvh";
}

const std::string kSmall =
    "HIERARCHY\n"                                                                 // 1
    "ROOT Hips\n"                                                                 // 2
    "{\n"                                                                         // 3
    "  OFFSET 0 0 0\n"                                                            // 4
    "  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"  // 5
    "  JOINT Spine\n"                                                             // 6
    "  {\n"                                                                       // 7
    "    OFFSET 0 10 0\n"                                                         // 8
    "    CHANNELS 3 xrotation YROTATION Zrotation\n"                              // 9
    "    End Site\n"                                                              // 10
    "    {\n"                                                                     // 11
    "      OFFSET 0 5 0\n"                                                        // 12
    "    }\n"                                                                     // 13
    "  }\n"                                                                       // 14
    "}\n"                                                                         // 15
    "MOTION\n"                                                                    // 16
    "Frames: 2\n"                                                                 // 17
    "Frame Time: 0.04\n"                                                          // 18
    "0 90 0 0 0 0 10 0 0\n"                                                       // 19
    "1 90 0 5 0 0 20 0 -5\n";                                                     // 20

// kSmall with line `line` (1-based) replaced by `text`.
std::string with_line(int line, const std::string& text) {
  std::string out;
  std::size_t start = 0;
  for (int l = 1; start < kSmall.size(); ++l) {
    const std::size_t end = kSmall.find('\n', start);
    out += l == line ? text : kSmall.substr(start, end - start);
    out += '\n';
    start = end + 1;
  }
  return out;
}

TEST(Bvh, ReadsTheCmuCapture) {
  const BvhFile f = read_bvh(cmu_path());
  const BvhMotion& m = f.motion;
  ASSERT_EQ(m.joints.size(), 31u);
  EXPECT_EQ(m.joints[0].name, "Hips");
  EXPECT_EQ(m.joints[0].parent, -1);
  EXPECT_EQ(m.channels, 96u);
  EXPECT_EQ(m.frames, 994u);
  EXPECT_NEAR(m.frame_time, 1.0 / 120, 1e-6);
  ASSERT_EQ(m.values.size(), 994u * 96u);
  // The first and the last values of the file.
  EXPECT_FLOAT_EQ(m.value(0, 0), 5.23f);
  EXPECT_FLOAT_EQ(m.value(993, 95), 19.734f);
  // Channel orders differ per joint: the arms are Z X Y, the rest Z Y X.
  const BvhJoint& shoulder = m.joints[static_cast<std::size_t>(m.find_joint("LeftShoulder"))];
  EXPECT_EQ(shoulder.channels,
            (std::vector<BvhChannel>{BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_rotation}));
  EXPECT_EQ(m.joints[static_cast<std::size_t>(m.find_joint("LeftElbow"))].parent, m.find_joint("LeftShoulder"));
  const BvhJoint& toe = m.joints[static_cast<std::size_t>(m.find_joint("LeftToe"))];
  EXPECT_TRUE(toe.has_end_site);
  EXPECT_FLOAT_EQ(toe.end_site.z, 1.13491f);
  EXPECT_FLOAT_EQ(m.joints[static_cast<std::size_t>(m.find_joint("LeftKnee"))].offset.y, -6.85026f);
  std::size_t ends = 0, channels = 0;
  for (const BvhJoint& j : m.joints) {
    ends += j.has_end_site;
    EXPECT_EQ(j.first_channel, channels) << j.name;
    channels += j.channels.size();
  }
  EXPECT_EQ(ends, 7u);  // two toes, the head, two finger tips, two thumbs
  EXPECT_TRUE(f.warnings.empty());
}

TEST(Bvh, ARepeatedOffsetWithTheSameValueIsRepairedWithAWarning) {
  const BvhFile f = parse_bvh(with_line(8, "    OFFSET 0 10 0 OFFSET 0 10 0"), "twice.bvh");
  EXPECT_EQ(f.motion.joints[1].offset, glm::vec3(0, 10, 0));
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_TRUE(has_warning(f.warnings, "twice.bvh:8:", "joint 'Spine' states its OFFSET twice"));
}

TEST(Bvh, WritesWhatItReads) {
  const BvhMotion m = read_bvh(cmu_path()).motion;
  const std::string text = to_bvh_text(m);
  const BvhFile back = parse_bvh(text, "back.bvh");
  EXPECT_TRUE(back.motion == m);
  EXPECT_TRUE(back.warnings.empty());
  TempDir dir;
  write_bvh(m, dir / "out.bvh");
  EXPECT_TRUE(read_bvh(dir / "out.bvh").motion == m);

  const BvhMotion small = parse_bvh(kSmall, "small.bvh").motion;
  ASSERT_EQ(small.joints.size(), 2u);
  EXPECT_EQ(small.joints[1].channels,
            (std::vector<BvhChannel>{BvhChannel::x_rotation, BvhChannel::y_rotation, BvhChannel::z_rotation}));
  EXPECT_TRUE(parse_bvh(to_bvh_text(small), "s.bvh").motion == small);
}

TEST(Bvh, AcceptsTheLayoutsWritersUse) {
  // Braces against the words, "Frames:N", CRLF line ends, a joint without channels.
  const std::string text =
      "HIERARCHY\r\nROOT Hips{\r\nOFFSET 0 0 0\r\nCHANNELS 3 Zrotation Yrotation Xrotation\r\n"
      "JOINT Tip{ OFFSET 0 1 0\r\nEnd Site{OFFSET 0 1 0}}}\r\nMOTION\r\nFrames:1\r\nFrame Time : 0.5\r\n1 2 3\r\n";
  const BvhMotion m = parse_bvh(text, "crlf.bvh").motion;
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_TRUE(m.joints[1].channels.empty());
  EXPECT_TRUE(m.joints[1].has_end_site);
  EXPECT_EQ(m.frames, 1u);
  EXPECT_EQ(m.frame_time, 0.5);
  EXPECT_EQ(m.values, (std::vector<float>{1, 2, 3}));
  EXPECT_TRUE(parse_bvh(to_bvh_text(m), "crlf.bvh").motion == m);
}

TEST(Bvh, BadFilesAreLocated) {
  const std::string f = "bad.bvh";
  EXPECT_PARSE_ERROR(parse_bvh("", f), f, 1, "expected 'HIERARCHY'");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(2, "JOINT Hips"), f), f, 2, "expected 'ROOT'");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(4, "  OFFSET 0 nan 0"), f), f, 4, "finite number");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(4, "  OFFSET 0 0"), f), f, 4, "3 numbers (x y z) after OFFSET");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(5, "  CHANNELS 7 Xposition"), f), f, 5, "channel count (0 to 6)");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(9, "    CHANNELS 3 Xrotation Wrotation Zrotation"), f), f, 9, "channel names");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(9, "    CHANNELS 3 Xrotation Xrotation Zrotation"), f), f, 9,
                     "each channel once in joint 'Spine'");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(9, "    CHANNELS 2 Xrotation Yrotation Zrotation"), f), f, 9,
                     "end of line after the 2 channels");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(6, "  JOINT Hips"), f), f, 6, "'Hips' again (first at line 2)");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(8, "    OFFSET 0 10 0 OFFSET 0 11 0"), f), f, 8,
                     "second one with another value");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(12, "      CHANNELS 1 Xrotation"), f), f, 12, "an End Site has no channels");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(8, "    JOINT Early {"), f), f, 8, "OFFSET before the children");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(16, "ROOT Again"), f), f, 16, "one ROOT");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(17, "Frames: two"), f), f, 17, "frame count");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(17, "Frames: -1"), f), f, 17, "frame count");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(18, "Frame Time: 0"), f), f, 18, "a finite number > 0");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(18, "Frame Time: inf"), f), f, 18, "a finite number > 0");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(19, "0 90 0 0 0 0 10 0"), f), f, 19,
                     "expected 9 values on the line of frame 1 (one per channel of the hierarchy), found 8");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(20, "1 90 0 5 0 0 20 0 -5 7"), f), f, 20, "frame 2");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(20, "1 90 0 5 0 nan 20 0 -5"), f), f, 20, "a channel value of frame 2");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(20, "1 90 0 5 0 x 20 0 -5"), f), f, 20, "a channel value of frame 2");
  // Truncated: the last frame line is missing, or the file stops in the hierarchy.
  EXPECT_PARSE_ERROR(parse_bvh(with_line(20, ""), f), f, 21, "expected 2 frames ('Frames:' on line 17), found 1");
  EXPECT_PARSE_ERROR(parse_bvh(kSmall.substr(0, kSmall.find("  }\n}")), f), f, 14, "'}' closing joint 'Spine'");
  EXPECT_PARSE_ERROR(parse_bvh(kSmall + "1 2 3\n", f), f, 21, "the end of the file after the 2 frames");
  EXPECT_PARSE_ERROR(parse_bvh(with_line(5, "  CHANNELS 0"), f), f, 19, "expected 3 values on the line of frame 1");
}

TEST(Bvh, AHierarchyNoFrameUsesMustStillBeClosed) {
  // No channels and no frames is a valid (if empty) file; no channels with frames is not.
  const std::string none = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
  EXPECT_EQ(parse_bvh(none, "n.bvh").motion.frames, 0u);
  EXPECT_PARSE_ERROR(parse_bvh("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n", "n.bvh"),
                     "n.bvh", 7, "no joint has a CHANNELS line");
}

TEST(Bvh, DeepAndHugeInputsEndInTimeWithoutRecursion) {
  // Chains 60,000 joints deep read, and 3,000 deep write back (the writer indents
  // by depth, so its text grows with the square of it); neither side recurses.
  auto chain = [](int n) {
    std::string deep = "HIERARCHY\nROOT J0\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n";
    for (int i = 1; i < n; ++i) deep += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
    for (int i = 0; i < n; ++i) deep += "}\n";
    return deep + "MOTION\nFrames: 1\nFrame Time: 0.1\n45\n";
  };
  EXPECT_EQ(parse_bvh(chain(60000), "deep.bvh").motion.joints.size(), 60000u);
  const BvhMotion m = parse_bvh(chain(3000), "deep.bvh").motion;
  EXPECT_TRUE(parse_bvh(to_bvh_text(m), "deep.bvh").motion == m);
  // More joints than the reader takes: an error, not a crash.
  std::string many = "HIERARCHY\nROOT J0\n{\nOFFSET 0 1 0\n";
  for (int i = 1; i < 70000; ++i) many += "JOINT J" + std::to_string(i) + " { OFFSET 0 1 0\n";
  EXPECT_PARSE_ERROR(parse_bvh(many, "many.bvh"), "many.bvh", 65535 + 4, "at most 65535 joints");
  // A frame count far beyond the text does not allocate for it.
  EXPECT_PARSE_ERROR(parse_bvh(with_line(17, "Frames: 100000000"), "big.bvh"), "big.bvh", 21,
                     "expected 100000000 frames");
}

TEST(Bvh, TheWriterRefusesWhatWouldNotReadBack) {
  BvhMotion m = parse_bvh(kSmall, "s.bvh").motion;
  BvhMotion bad = m;
  bad.joints[1].name = "two words";
  EXPECT_THROW((void)to_bvh_text(bad), std::invalid_argument);
  bad = m;
  bad.values.pop_back();
  EXPECT_THROW((void)to_bvh_text(bad), std::invalid_argument);
  bad = m;
  bad.values[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)to_bvh_text(bad), std::invalid_argument);
  bad = m;
  bad.frame_time = 0;
  EXPECT_THROW((void)to_bvh_text(bad), std::invalid_argument);
  bad = m;
  bad.joints[1].first_channel = 0;
  EXPECT_THROW((void)to_bvh_text(bad), std::invalid_argument);
  EXPECT_THROW((void)to_bvh_text(BvhMotion{}), std::invalid_argument);
}

}  // namespace
}  // namespace simhuman::io
