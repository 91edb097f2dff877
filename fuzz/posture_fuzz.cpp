// libFuzzer target: the posture (.pos) reader. Any input must either parse or throw
// simhuman::io::ParseError. Inputs that parse must survive to_posture_text ->
// parse_posture unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "io/posture_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  simhuman::Posture posture;
  try {
    posture = simhuman::io::parse_posture(text, "fuzz.pos");
  } catch (const simhuman::io::ParseError&) {
    return 0;
  }
  simhuman::Posture back = simhuman::io::parse_posture(simhuman::io::to_posture_text(posture), "fuzz.pos");
  if (!(back == posture)) std::abort();
  return 0;
}
