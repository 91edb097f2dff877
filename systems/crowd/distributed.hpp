// One crowd over several processes (MPI ranks, or any Comm): the plan is cut into
// one region per process (decomposition.hpp); each process runs the whole crowd
// tick (CrowdRun, every system on its own threads) on the people inside its
// region, with read-only ghosts of the others' people near its borders, and hands
// people who walk out of its region to the process whose region they entered.
//
//   tick   CrowdRun::step on this process's people; inside it, crowd.halo (after
//          crowd.exits, before crowd.measure) swaps ghosts: each person on the
//          plan goes to every other process whose region is nearer than the halo
//          width (Ghost, 24 bytes: id, position, velocity, radius); only the
//          processes of neighbouring regions talk to each other
//   then   migration: people now outside this region go, as their whole state
//          (person_state.hpp), to their new process, which spawns them from the
//          same body template; the ghost lists are patched so that each process
//          still sees everyone within the halo of its region
//   every rebalance_interval s: if the most people on one process exceeds the mean
//          by rebalance_threshold, the regions are cut again from everyone's
//          position and people move to their new process (the ghosts are swapped
//          afresh)
//
// Every per-person computation reads only the person and what lies within the
// halo (docs/crowds.md §9 gives the ranges), and ties between people are broken
// by CrowdMember::id, never by where a person sits in a process's storage, so the
// people end in the same state however many processes share them: people_hash()
// equals CrowdRun's people_hash of the single-process run.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "io/scene.hpp"
#include "systems/crowd/checkpoint.hpp"
#include "systems/crowd/comm.hpp"
#include "systems/crowd/decomposition.hpp"
#include "systems/crowd/run.hpp"

namespace simhuman::crowd {

struct DistributedOptions {
  CrowdRunOptions run;  ///< threads, dt, seed, locomotion (`select` is the decomposition's)
  /// s of simulated time between checks of the balance (0: the first cut stays).
  double rebalance_interval = 10.0;
  /// Re-cut when the most people on one process exceed the mean by this factor.
  double rebalance_threshold = 1.25;
  /// Go on from this checkpoint (written by any number of processes): each
  /// process takes the people now in its region; the first keeps the statistics.
  const Checkpoint* resume = nullptr;
};

/// What the distribution cost (this process's share, or summed over all: totals()).
struct DistributedCounters {
  std::uint64_t ticks = 0;
  std::uint64_t ghosts = 0;           ///< ghosts received, summed over ticks
  std::uint64_t halo_bytes = 0;       ///< bytes sent in the halo exchange, summed over ticks
  std::uint64_t migrations = 0;       ///< people handed to another process
  std::uint64_t migration_bytes = 0;  ///< their records' bytes
  std::uint64_t rebalances = 0;       ///< re-cuts of the regions
  std::uint64_t draw_gathers = 0;     ///< gather_poses calls
  std::uint64_t draw_bytes = 0;       ///< bytes of poses sent to process 0
  double halo_s = 0, migrate_s = 0;   ///< wall seconds in the exchange and the migration (this process)
};

/// The balance: people per process over the mean (1 is even).
struct Balance {
  double initial = 0;  ///< after the first cut
  double worst = 0;    ///< the worst seen at a check
  double last = 0;     ///< at the last check (after its re-cut, if any)
  /// Each re-cut: (time s, imbalance before, imbalance after).
  std::vector<std::array<double, 3>> recuts;
};

class DistributedCrowd {
 public:
  /// Builds this process's share of the crowd (every process builds the same
  /// templates, plan and placements, and spawns its own). A collective. Throws
  /// what CrowdRun throws.
  DistributedCrowd(const io::Scene& scene, Comm& comm, const DistributedOptions& options = {});
  ~DistributedCrowd();
  DistributedCrowd(const DistributedCrowd&) = delete;
  DistributedCrowd& operator=(const DistributedCrowd&) = delete;

  /// One tick everywhere, then the migration (and a re-cut when due). A collective.
  void step();
  /// Ticks until `seconds` have passed or nobody anywhere is left to move, as
  /// CrowdRun::run_for (the same ticks: the runs end in the same state).
  /// `progress` as there, with the people on the whole plan. A collective.
  /// `after_tick`, when given, is called after every tick (on every process).
  void run_for(double seconds, const std::function<void(double, std::size_t)>& progress = {},
               const std::function<void()>& after_tick = {});

  CrowdRun& local() { return *run_; }
  const CrowdRun& local() const { return *run_; }
  Comm& comm() { return *comm_; }
  const Decomposition& decomposition() const { return decomposition_; }
  /// The processes this one swaps ghosts with (its region's neighbours).
  const std::vector<int>& neighbours() const { return neighbours_; }
  /// m: how near another process's region a person must be to be its ghost.
  float halo() const { return halo_; }

  /// Collectives.
  std::size_t remaining();  ///< people on the whole plan
  std::size_t moving();     ///< still to arrive or leave, everywhere
  std::vector<std::uint64_t> people_per_process();
  std::vector<std::uint64_t> neighbours_per_process();  ///< how many processes each swaps ghosts with
  std::uint64_t people_hash();                          ///< as crowd::people_hash of the single-process run
  CrowdStats stats();                                   ///< everyone's, merged (see merge_stats)
  /// The whole crowd as one checkpoint, on process 0 (the others get theirs
  /// without people: the records travel to process 0 only).
  Checkpoint checkpoint();
  /// Every process's people's poses on process 0, by id (the others get none):
  /// what it needs to draw them (CrowdRun::show). Counts draw_bytes.
  std::vector<PersonPose> gather_poses();
  /// Writes checkpoint() to `file` from process 0 (FILE.tmp renamed over FILE).
  void save(const std::filesystem::path& file);
  DistributedCounters totals();  ///< counters summed over processes (halo_s, migrate_s: the most)
  const DistributedCounters& counters() const { return counters_; }
  const Balance& balance() const { return balance_; }

 private:
  void exchange_ghosts(std::span<const Ghost> mine, CrowdGhosts& ghosts);
  /// `anywhere`: after a re-cut people may go to any process; else only to neighbours.
  void migrate(bool anywhere = false);
  void find_neighbours();
  void rebalance();

  Comm* comm_;
  DistributedOptions options_;
  Decomposition decomposition_;
  float halo_ = 0;
  /// The processes whose regions lie within the halo (plus a metre) of this one's:
  /// the only ones ghosts and tick-by-tick migrations go to and come from.
  std::vector<int> neighbours_;
  std::unique_ptr<CrowdRun> run_;
  DistributedCounters counters_;
  Balance balance_;
  double next_balance_ = 0;
  std::vector<Bytes> out_;
};

/// The halo width for these settings and a crowd whose fastest free speed is
/// `max_speed` m/s: the farthest any per-person computation looks at others (the
/// avoidance's neighbour distance, the walker brake's sweep, the density disc),
/// plus a margin. docs/crowds.md §9.
float halo_width(const CrowdSettings& settings, float max_speed);

/// The processes' statistics as one (counts summed, times and depths their
/// extremes, area samples and density maps added up sample by sample).
CrowdStats merge_stats(std::span<const CrowdStats> parts);

}  // namespace simhuman::crowd
