// BVH motion capture files (Biovision hierarchy), read and written.
//
// The format (text, whitespace separated; '\n' or "\r\n" line ends):
//
//   HIERARCHY
//   ROOT Hips                          one skeleton per file
//   {
//     OFFSET 0 0 0                     from the parent joint, in the file's units
//     CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
//     JOINT LeftHip { OFFSET ... CHANNELS 3 Zrotation Yrotation Xrotation ... }
//     End Site { OFFSET 0 -0.5 0 }     a chain's tip: an offset only
//   }
//   MOTION
//   Frames: 994
//   Frame Time: 0.0083333              seconds
//   5.23 16.9 -33.9 ...                one line per frame, one value per channel
//
// What is checked (ParseError, "file:line:column: expected ..., found ..."): the
// keywords and braces in their places; every joint with one OFFSET of three finite
// numbers before its children and at most one CHANNELS line of 0 to 6 distinct
// channel names (Xposition ... Zrotation, any letter case); unique joint names;
// Frames a whole number and Frame Time a finite number of seconds > 0; each frame
// line with exactly as many finite values as the hierarchy has channels; as many
// frame lines as Frames says (a truncated file says where it ended). Inputs of
// any size or nesting take time linear in their length and never recurse.
//
// One repair, reported in `warnings` (with the line): a joint that states its
// OFFSET a second time with the same value keeps it;
// a second OFFSET with another value is an error.
//
// The writer emits tabs, the channels as given, and each number in the shortest
// form that reads back to the same float, so parse_bvh(to_bvh_text(m)) == m.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "components/mocap.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io {

struct BvhFile {
  BvhMotion motion;
  std::vector<std::string> warnings;  ///< "file:line: what was repaired"
};

/// Parses BVH text. Throws ParseError.
BvhFile parse_bvh(std::string_view text, std::string_view file_name);
/// Reads a BVH file. Throws FileError or ParseError.
BvhFile read_bvh(const std::filesystem::path& path);

/// The file text for a motion. Throws std::invalid_argument when it could not be
/// read back: no joints, joints not in depth-first order, a name that is not one word, a
/// joint's first_channel out of step, a value count other than frames × channels,
/// or a non-finite value.
std::string to_bvh_text(const BvhMotion& motion);
/// Writes the motion atomically (a temporary file renamed over the target).
void write_bvh(const BvhMotion& motion, const std::filesystem::path& path);

/// The channel's name as BVH writes it ("Xposition" ... "Zrotation").
const char* bvh_channel_name(BvhChannel c);

}  // namespace simhuman::io
