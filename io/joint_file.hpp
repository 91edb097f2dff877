// The joint hierarchy file (".dat"): names the VRML geometry and describes the
// joint tree, as in the original Simulated Human program:
//
//   MESH man.wrl              path of the VRML file, relative to this file's folder
//   NODE Hip                  a joint; its name is also the name of the mesh it moves
//   centre 0 0.4 0            centre of rotation, metres, model space
//   min 0 0 0                 lower rotation limits about x, y, z, radians
//   max 0 0 0                 upper rotation limits about x, y, z, radians
//   NODE Abdomen              child joints nest inside their parent ...
//   ...
//   END Abdomen
//   END Hip                   ... and every NODE is closed by END (name optional)
//
// Details of this implementation:
// - Tokens are separated by any whitespace; indentation is free. '#' at the start
//   of a token begins a comment to the end of the line. MESH takes the rest of its
//   line (so paths may contain spaces).
// - centre (also spelled center), min and max may appear once each per NODE, in
//   any order, anywhere inside the NODE's block; a missing one is 0 0 0.
// - The name after END is optional and must be on END's line. If it names an
//   outer open NODE instead of the innermost one, that is an error (a missing END).
//   Compatibility: a name that matches no open NODE (such as the original sample's
//   "END Adbomen" closing Abdomen) is accepted with a warning.
// - Several top-level NODEs (a forest) are allowed; at least one is required.
// - Errors (ParseError, "file:line:column: expected ..., found ..."): missing
//   MESH, unknown keywords, duplicate NODE names or attributes, NaN/infinite or
//   malformed numbers, min > max on an axis, missing END / truncated input, END
//   without NODE, nesting deeper than 256; and in load_body, a NODE with no mesh
//   of the same name in the VRML file.
//
// Joints are returned in depth-first pre-order (parents before children).
#pragma once
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "components/body_model.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io {

/// Parses a joint hierarchy file on its own. The MESH path goes to *mesh_file
/// when given; warnings (mismatched END names) are appended to *warnings when
/// given. JointDef::mesh is left -1.
std::vector<JointDef> parse_joint_file(std::string_view text, std::string_view file_name,
                                       std::string* mesh_file = nullptr, std::vector<std::string>* warnings = nullptr);

/// Reads a .dat, then the VRML file its MESH line names (relative to the .dat's
/// folder), and links each joint to the mesh of the same name. The result has
/// the VRML file's meshes, the .dat's joints (replacing any H-Anim joints in the
/// VRML file), mesh_file = the MESH text, and name = the VRML file's explicit name
/// (WorldInfo title / Humanoid name) or else the .dat file's stem.
BodyModel load_body(const std::filesystem::path& dat, std::vector<std::string>* warnings = nullptr);

/// The joint file text for the model. MESH is model.mesh_file, or
/// "<model.name>.wrl" when that is empty. Every joint must move the mesh of its own
/// name (JointDef::mesh valid and meshes[mesh].name == name), since the format links
/// them by name. Throws std::invalid_argument when that fails, when a joint name is
/// empty, holds whitespace or starts with '#', is repeated, when the parent links
/// do not form a forest (or nest deeper than 256), or the MESH path cannot be
/// written on one line.
std::string to_joint_file(const BodyModel& model);
/// Writes to_joint_file(model) atomically.
void write_joint_file(const BodyModel& model, const std::filesystem::path& dat);

/// Writes both files: the .dat at `dat` and the VRML file at the MESH path
/// (model.mesh_file, or "<dat stem>.wrl" when empty) relative to the .dat's folder.
/// load_body(dat) then gives back the model (with mesh_file set).
void save_body(const BodyModel& model, const std::filesystem::path& dat);

}  // namespace simhuman::io
