// A crowd scene run end to end: the people of a scene file's plan (population.hpp)
// in an ecs::App with the locomotion, posing and crowd plugins, stepped at a fixed
// rate, with what they did (CrowdStats) and the world's hash. `simhuman crowd`,
// the crowd benchmarks and the validation tests all run scenes through this.
//
//   io::Scene scene = io::read_scene("data/scenes/evacuation.json");
//   crowd::CrowdRun run(scene, {.threads = 2});
//   run.run_for(300.0);                       // or until run.remaining() == 0
//   const crowd::CrowdStats& st = run.stats();
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "components/person.hpp"
#include "ecs/app.hpp"
#include "io/scene.hpp"
#include "systems/crowd/checkpoint.hpp"
#include "systems/crowd/crowd.hpp"
#include "systems/crowd/person_state.hpp"
#include "systems/crowd/population.hpp"

namespace simhuman::crowd {

struct CrowdRunOptions {
  unsigned threads = 1;                 ///< pool participants (0: every core)
  double fixed_dt = 1.0 / 60;           ///< s per tick
  std::optional<std::uint64_t> seed{};  ///< none: the scene's crowd.seed
  /// Full humans on the walk machine, or PointMovers; none: as the scene says.
  std::optional<bool> walkers{};
  bool reduced_bodies = false;  ///< the generator's reduced (crowd) mesh for the templates
  /// Which of the placed people to spawn here, by id (placement index), in the
  /// order given; none: everyone. A rank of a distributed crowd spawns its share.
  std::function<std::vector<std::uint32_t>(std::span<const Placement>)> select{};
  /// Go on from this checkpoint (checkpoint.hpp) instead of the start: the plan's
  /// events replayed to its tick, its people (those `select` picks, by where they
  /// are now: the Placements it is given hold their present positions) restored.
  /// Throws CheckpointError when it was written for another scene, seed,
  /// locomotion or tick length.
  const Checkpoint* resume = nullptr;
  /// With `resume`: take the checkpoint's statistics (false: start them from zero,
  /// as the other processes of a distributed crowd do; the first keeps them).
  bool resume_stats = true;
};

/// What drawing needs of a person (a distributed crowd's first process films the
/// people the others move): its id, root and joint angles. About 250 bytes.
struct PersonPose {
  std::uint32_t id = 0;
  RootTransform root;
  std::vector<glm::vec3> angles;  ///< radians, per joint (BodyModel order)
};

class CrowdRun {
 public:
  /// Builds the crowd. Throws CrowdError (people that do not fit, a scene without
  /// regions, a goal the plan lacks) or NavMeshError (nothing walkable), each
  /// naming the scene file.
  CrowdRun(const io::Scene& scene, const CrowdRunOptions& options = {});
  ~CrowdRun();
  CrowdRun(const CrowdRun&) = delete;
  CrowdRun& operator=(const CrowdRun&) = delete;

  /// One fixed tick of every system.
  void step();
  /// Ticks until `seconds` of simulated time have passed or nobody is left to move
  /// (everyone out or arrived); `progress`, when given, is called about once per
  /// simulated second with (time, people still on the plan).
  void run_for(double seconds, const std::function<void(double, std::size_t)>& progress = {});

  ecs::App& app() { return app_; }
  ecs::World& world() { return app_.world(); }
  const ecs::World& world() const { return app_.world(); }
  const CrowdStats& stats() const;
  const CrowdScene& scene() const;
  const std::vector<BodyTemplate>& templates() const { return templates_; }
  double time() const;
  /// People on the plan (not yet out).
  std::size_t remaining() const;
  /// People still to arrive or leave.
  std::size_t moving() const;
  /// The entities by CrowdMember::id (null once the person has left, and for
  /// those another process moves).
  const std::vector<ecs::Entity>& people() const { return people_; }
  /// Everyone the scene placed, by id (here or not).
  const std::vector<Placement>& placements() const { return placements_; }
  /// Takes in a person from another process (its record, person_state.hpp).
  /// Throws PersonStateError for a bad record, or one whose person is here already.
  ecs::Entity adopt(ByteReader& record);
  /// Writes person `id`'s record and removes the person from this world.
  void release(std::uint32_t id, ByteWriter& record);
  /// The poses of the people here (for drawing elsewhere), by id.
  std::vector<PersonPose> poses() const;
  /// Makes this run a replica for drawing, never stepped: its people become the
  /// ones posed (spawned from their templates, posed, those not listed removed),
  /// its time and plan (doors, exits, fires) those after `tick` ticks. Throws
  /// CrowdError for an unknown id or a pose of the wrong joint count.
  void show(std::span<const PersonPose> poses, std::uint64_t tick);
  /// This run as a checkpoint: its tick, its statistics, its people's records.
  Checkpoint checkpoint() const;
  /// The scene as this run placed it (its placements, templates and seed): a
  /// checkpoint must have been written for the same one.
  std::uint64_t fingerprint() const { return fingerprint_; }
  /// Each person's state hash (person_state_hash), by id, of those here.
  std::vector<std::pair<std::uint32_t, std::uint64_t>> person_hashes() const;
  /// Hash of every person's crowd state, root and joints, and of the run's record
  /// (CrowdStats: who left or arrived when and by which exit, the lines crossed,
  /// overlaps and walls entered, the ticks run): equal for equal runs on any thread
  /// count. With the record in it, a run everyone has left still tells runs apart.
  std::uint64_t world_hash() const;
  /// Problems found when building that do not stop the run (a region whose people
  /// cannot reach their goal), each naming the region and a person.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  void spawn_selected(const CrowdRunOptions& o);
  void resume_from(const Checkpoint& c, const CrowdRunOptions& o);

  ecs::App app_;
  std::vector<BodyTemplate> templates_;
  std::vector<ecs::Entity> people_;
  std::vector<Placement> placements_;
  std::vector<std::string> warnings_;
  std::string name_;
  std::uint64_t seed_ = 0, fingerprint_ = 0;
  double fixed_dt_ = 1.0 / 60;
  std::uint64_t shown_tick_ = 0;  ///< a replica's plan replayed this far (show)
  bool walkers_ = true;
};

/// One hash of a crowd's people, from person_hashes (every process's, in any order)
/// and the record of who left and arrived: equal for the same crowd in the same
/// state however it was split over processes.
std::uint64_t people_hash(std::vector<std::pair<std::uint32_t, std::uint64_t>> person_hashes, const CrowdStats& stats);

/// The CrowdSettings a scene's "crowd" object asks for.
CrowdSettings crowd_settings(const io::SceneCrowd& c);

}  // namespace simhuman::crowd
