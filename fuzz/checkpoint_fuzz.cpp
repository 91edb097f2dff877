// libFuzzer target: crowd checkpoints (systems/crowd/checkpoint.hpp) and the
// person records inside them (person_state.hpp): any bytes give a Checkpoint or a
// CheckpointError, and any record a person or a PersonStateError, never a crash.
#include <cstddef>
#include <cstdint>
#include <span>

#include "ecs/world.hpp"
#include "systems/crowd/checkpoint.hpp"
#include "systems/crowd/population.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace simhuman::crowd;
  // Two reduced bodies (a man and a woman), made once: records name them by index.
  static const std::vector<BodyTemplate> templates = make_templates({.seed = 1, .templates = 2, .reduced = true});
  try {
    const Checkpoint c = parse_checkpoint(std::as_bytes(std::span(data, size)), "fuzz.ckpt");
    simhuman::ecs::World w;
    for (const Bytes& r : c.records) {
      ByteReader in(r, "fuzz record");
      try {
        (void)read_person(w, in, templates);
      } catch (const PersonStateError&) {
      }
    }
  } catch (const CheckpointError&) {
  }
  return 0;
}
