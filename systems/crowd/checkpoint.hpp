// Crowd checkpoints: a run saved to a file and resumed later, on the same or a
// different number of processes, ending in the same state as if it had never
// stopped. A checkpoint holds the tick count, the statistics so far, and every
// person's whole state (person_state.hpp); the plan's state (doors, exits, the fire
// and the navigation mesh it changed) is a function of time alone, so a resumed
// run replays the plan's events up to the checkpoint's tick instead of storing it.
//
//   crowd::write_checkpoint("run.ckpt", run.checkpoint());   // or DistributedCrowd::save
//   crowd::Checkpoint c = crowd::read_checkpoint("run.ckpt");
//   crowd::CrowdRun resumed(scene, {.resume = &c});
//
// The file (little-endian; docs/crowds.md §9 gives the layout):
//   magic "SHCRWDCK", u32 version (kCheckpointVersion)
//   the run: scene name, the scene's fingerprint (its placements and templates),
//            seed, locomotion, fixed dt, ticks done, frames, elapsed seconds
//   the statistics (write_stats), then u32 people and per person u32 length + record
//   u64 hash of every byte before it
// A writer writes FILE.tmp and renames it over FILE, so a run killed while writing
// keeps its previous checkpoint. The reader throws CheckpointError naming the file
// and the byte for a truncated, corrupt or foreign file.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "systems/crowd/comm.hpp"
#include "systems/crowd/crowd.hpp"
#include "systems/crowd/person_state.hpp"

namespace simhuman::crowd {

inline constexpr std::uint32_t kCheckpointVersion = 1;

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  std::string scene;              ///< the scene's file name, for messages
  std::uint64_t fingerprint = 0;  ///< of the scene's placements and templates (scene_fingerprint)
  std::uint64_t seed = 0;
  bool walkers = true;
  double fixed_dt = 1.0 / 60;
  std::uint64_t fixed_tick = 0;  ///< ticks done
  std::uint64_t frame = 0;
  double elapsed = 0;
  CrowdStats stats;  ///< everyone's, merged
  /// The people on the plan: their ids, positions (floor m) and state records.
  std::vector<std::uint32_t> ids;
  std::vector<glm::vec2> positions;
  std::vector<Bytes> records;
  double time() const { return static_cast<double>(fixed_tick) * fixed_dt; }
};

/// CrowdStats as bytes and back (checkpoints, and gathering them from processes).
void write_stats(const CrowdStats& s, ByteWriter& out);
CrowdStats read_stats(ByteReader& in);

/// The checkpoint as bytes, and back. parse_checkpoint checks the framing, the
/// version and the hash, not the people's records (CrowdRun reads those when it
/// adopts them); `where` names the source in errors.
Bytes checkpoint_bytes(const Checkpoint& c);
Checkpoint parse_checkpoint(std::span<const std::byte> bytes, const std::string& where);

/// Writes FILE.tmp, then renames it to FILE. Throws CheckpointError when it cannot.
void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c);
/// Reads and parses a checkpoint file. Throws CheckpointError naming it.
Checkpoint read_checkpoint(const std::filesystem::path& file);

}  // namespace simhuman::crowd
