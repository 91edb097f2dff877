// libFuzzer target: the BVH reader (io/bvh_file.hpp). Any input must either parse or
// throw simhuman::io::ParseError; what parses must survive to_bvh_text -> parse_bvh
// unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "io/bvh_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  simhuman::io::BvhFile file;
  try {
    file = simhuman::io::parse_bvh(text, "fuzz.bvh");
  } catch (const simhuman::io::ParseError&) {
    return 0;
  }
  const simhuman::io::BvhFile back = simhuman::io::parse_bvh(simhuman::io::to_bvh_text(file.motion), "fuzz.bvh");
  if (!(back.motion == file.motion)) std::abort();
  return 0;
}
