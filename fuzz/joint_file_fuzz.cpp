// libFuzzer target: the joint hierarchy (.dat) reader. Any input must either parse
// or throw simhuman::io::ParseError. Inputs that parse must survive
// to_joint_file -> parse_joint_file unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "io/joint_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  simhuman::BodyModel model;
  std::vector<std::string> warnings;
  try {
    model.joints = simhuman::io::parse_joint_file(text, "fuzz.dat", &model.mesh_file, &warnings);
  } catch (const simhuman::io::ParseError&) {
    return 0;
  }
  for (auto& j : model.joints) {  // the writer needs a mesh of each joint's name
    j.mesh = static_cast<int>(model.meshes.size());
    model.meshes.emplace_back();
    model.meshes.back().name = j.name;
  }
  std::string written;
  try {
    written = simhuman::io::to_joint_file(model);
  } catch (const std::invalid_argument&) {
    return 0;  // e.g. a MESH path holding a carriage return
  }
  std::string mesh;
  auto back = simhuman::io::parse_joint_file(written, "fuzz.dat", &mesh);
  if (back.size() != model.joints.size() || mesh != model.mesh_file) std::abort();
  for (std::size_t i = 0; i < back.size(); ++i) {
    back[i].mesh = model.joints[i].mesh;
    if (!(back[i] == model.joints[i])) std::abort();
  }
  return 0;
}
