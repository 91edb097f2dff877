#include "io/model_file.hpp"

#include "io/joint_file.hpp"
#include "io/vrml.hpp"

namespace simhuman::io {

BodyModel load_model(const std::filesystem::path& path, std::vector<std::string>* warnings) {
  std::string ext = path.extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  if (ext == ".dat") return load_body(path, warnings);
  if (ext == ".wrl" || ext == ".vrml") {
    VrmlReadResult r = read_vrml_with_warnings(path);
    if (warnings) warnings->insert(warnings->end(), r.warnings.begin(), r.warnings.end());
    return std::move(r.model);
  }
  throw FileError("cannot load '" + display_name(path) +
                  "': expected a .dat (joint hierarchy) or .wrl (VRML97 / H-Anim) file");
}

}  // namespace simhuman::io
