// libFuzzer target: the joint map reader (io/joint_map_file.hpp). Any input must
// either parse or throw simhuman::io::ParseError; what parses must read back the same
// through to_joint_map_text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "io/joint_map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<simhuman::JointMapEntry> map;
  try {
    map = simhuman::io::parse_joint_map(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.map");
  } catch (const simhuman::io::ParseError&) {
    return 0;
  }
  if (simhuman::io::parse_joint_map(simhuman::io::to_joint_map_text(map), "fuzz.map") != map) std::abort();
  return 0;
}
