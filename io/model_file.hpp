// Loading a body model from whichever file names it, by extension:
//   .dat                 joint hierarchy file + the VRML file its MESH line names (load_body)
//   .wrl, .vrml          VRML97 file, plain or H-Anim (read_vrml)
// Extensions are matched case-insensitively.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "components/body_model.hpp"

namespace simhuman::io {

/// Loads the model; warnings (skipped nodes, ...) are appended to *warnings when
/// given. Throws FileError for an unknown extension or an unreadable file, and
/// ParseError for bad content.
BodyModel load_model(const std::filesystem::path& path, std::vector<std::string>* warnings = nullptr);

}  // namespace simhuman::io
