// Joint map files (".map"): which joint of a motion capture drives which joint of a
// body, for skeletons whose names no built-in convention knows (systems/mocap.hpp
// knows CMU, Mixamo, H-Anim and simhuman's own names).
//
// Format, version 1 (UTF-8 text, line oriented; '#' at the start of a token starts
// a comment to the end of the line):
//
//   SIMHUMAN-JOINTMAP 1          required first line
//   Hip          pelvis          <body joint> <capture joint>, one pair a line
//   Left_Thigh   thigh.L
//   Left_Shin    -               '-': the body joint follows its parent (no capture joint)
//
// Body joints the file does not list follow their parents too; the body's root
// always takes the capture's root unless the file maps it. Each body joint and
// each capture joint appears at most once. With a body and a capture given, every
// name must be one of theirs (ParseError at its line and column, naming the file).
#pragma once
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "components/body_model.hpp"
#include "components/mocap.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io {

/// Parses a joint map. Throws ParseError.
std::vector<JointMapEntry> parse_joint_map(std::string_view text, std::string_view file_name,
                                           const BodyModel* body = nullptr, const BvhMotion* capture = nullptr);
/// Reads a joint map file. Throws FileError or ParseError.
std::vector<JointMapEntry> read_joint_map(const std::filesystem::path& path, const BodyModel* body = nullptr,
                                          const BvhMotion* capture = nullptr);
/// The file text for a map (what parse_joint_map reads back unchanged).
std::string to_joint_map_text(const std::vector<JointMapEntry>& map);

}  // namespace simhuman::io
