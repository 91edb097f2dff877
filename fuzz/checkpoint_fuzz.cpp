// libFuzzer target: crowd checkpoints (systems/crowd/checkpoint.hpp) and the
// person records inside them (person_state.hpp): any bytes give a Checkpoint or a
// CheckpointError, and any record a person or a PersonStateError, never a crash.
// A checkpoint's hash turns away almost every mutation before its fields are read,
// so the first byte picks what the rest is fed to: 'C' a whole checkpoint, 'P' one
// person record, 'S' the statistics (the seeds in fuzz/seeds/checkpoint/ hold one
// of each, taken from a run of head_on.json).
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
  if (size == 0) return 0;
  const auto rest = std::as_bytes(std::span(data + 1, size - 1));
  if (data[0] == 'P') {
    simhuman::ecs::World w;
    ByteReader in(rest, "fuzz record");
    try {
      (void)read_person(w, in, templates);
    } catch (const PersonStateError&) {
    }
    return 0;
  }
  if (data[0] == 'S') {
    ByteReader in(rest, "fuzz statistics");
    try {
      (void)read_stats(in);
    } catch (const PersonStateError&) {
    }
    return 0;
  }
  try {
    const Checkpoint c = parse_checkpoint(rest, "fuzz.ckpt");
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
