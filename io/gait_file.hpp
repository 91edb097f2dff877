// Loading a body's walking postures: the dissertation's keyframe files rest.pos,
// walk1.pos, walk2.pos, side1.pos and side2.pos (Results §1.2), read from one
// folder, and the GaitAsset made from them.
//
// read_gait_postures is plain io. load_gait also calls systems::make_gait; it is
// defined here, inline, so that simhuman::io itself does not link the systems
// library (systems never depends on io): a program calling it links both, as the
// app and the tests do.
#pragma once
#include <filesystem>
#include <memory>

#include "components/body_model.hpp"
#include "components/posture.hpp"
#include "components/walk.hpp"
#include "systems/walk.hpp"

namespace simhuman::io {

/// The five walking postures of a body.
struct GaitPostures {
  Posture rest, walk1, walk2, side1, side2;
};

/// Reads <dir>/rest.pos, walk1.pos, walk2.pos, side1.pos and side2.pos, checking
/// their joint names against `body`. Throws FileError or ParseError (see
/// io/posture_file.hpp) naming the file.
GaitPostures read_gait_postures(const BodyModel& body, const std::filesystem::path& dir);

/// systems::make_gait over read_gait_postures(body, dir).
inline std::shared_ptr<const GaitAsset> load_gait(const BodyModel& body, const std::filesystem::path& dir) {
  const GaitPostures p = read_gait_postures(body, dir);
  return systems::make_gait(body, p.rest, p.walk1, p.walk2, p.side1, p.side2);
}

}  // namespace simhuman::io
