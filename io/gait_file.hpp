// Reading a body's walking postures: the dissertation's keyframe files rest.pos,
// walk1.pos, walk2.pos, side1.pos and side2.pos (Results §1.2), read from one
// folder. Plain io: the GaitAsset is made from them on the systems side,
//
//   auto gait = systems::make_gait(body, io::read_gait_postures(body, dir));
#pragma once
#include <filesystem>

#include "components/body_model.hpp"
#include "components/walk.hpp"

namespace simhuman::io {

/// Reads <dir>/rest.pos, walk1.pos, walk2.pos, side1.pos and side2.pos, checking
/// their joint names against `body`. Throws FileError or ParseError (see
/// io/posture_file.hpp) naming the file.
GaitPostures read_gait_postures(const BodyModel& body, const std::filesystem::path& dir);

}  // namespace simhuman::io
