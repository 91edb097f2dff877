// Posture files (".pos"): one keyframe — rotation angles for some of a body's joints.
//
// Format, version 1 (UTF-8 text, line oriented; '\n' or "\r\n" line ends):
//
//   SIMHUMAN-POSTURE 1        required first line (blank and comment lines may precede it)
//   # any comment             '#' at the start of a token starts a comment to end of line
//   NAME walk1                optional, at most once, before the first joint line
//   Hip 0 0 0                 one line per joint: <joint> <x> <y> <z>
//   Left_Thigh -0.5 0 0.1     rotation about the x, y and z axes, in radians
//
// - Joint and posture names are single tokens (no whitespace, not starting with
//   '#'); "NAME" and "SIMHUMAN-POSTURE" cannot be joint names. A joint appears at
//   most once. Joints not listed keep their angles when the posture is applied.
// - Angles are decimal or hexadecimal numbers (sign, '.', exponent allowed),
//   finite and within float range; exactly three per joint line.
// - The writer emits the header, NAME (when the name is not empty) and one line per
//   joint with the shortest decimal form that reads back to the identical float,
//   so parse_posture(to_posture_text(p)) == p.
// - Errors (ParseError, "file:line:column: expected ..., found ..."): a missing or
//   unsupported header, a repeated or misplaced NAME, duplicate joints, missing,
//   extra, malformed, NaN or infinite numbers, and — when a body is given — joint
//   names the body does not have.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>

#include "components/body_model.hpp"
#include "components/posture.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io {

/// Parses posture text. When body is given, every joint name must be one of its joints.
Posture parse_posture(std::string_view text, std::string_view file_name, const BodyModel* body = nullptr);
/// Reads a posture file. Throws FileError or ParseError.
Posture read_posture(const std::filesystem::path& path, const BodyModel* body = nullptr);

/// The file text for a posture. Throws std::invalid_argument when a name cannot be
/// written as one token, a joint repeats, or an angle is not finite.
std::string to_posture_text(const Posture& posture);
/// Writes the posture atomically: a temporary file in the same folder renamed over
/// the target; on failure the temporary is removed, FileError is thrown and the
/// target is untouched.
void write_posture(const Posture& posture, const std::filesystem::path& path);

}  // namespace simhuman::io
