// libFuzzer target for io/scene.hpp: any bytes either parse or raise ParseError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "io/scene.hpp"
#include "io/text_scanner.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)simhuman::io::parse_scene(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json", "/base");
  } catch (const simhuman::io::ParseError&) {
  }
  return 0;
}
