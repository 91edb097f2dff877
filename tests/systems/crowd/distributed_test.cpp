// One crowd over several processes (systems/crowd/distributed.hpp): the regions of
// the recursive bisection, a person's whole state as bytes (migration and
// checkpoints), a crowd whose storage order changes mid-run, and DistributedCrowd
// on ranks that are threads of this test (ThreadCommGroup) ending in the same
// people as one process. The same runs over MPI processes are tests/mpi/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <thread>

#include "components/crowd.hpp"
#include "components/joint.hpp"
#include "components/transform.hpp"
#include "io/scene.hpp"
#include "systems/crowd/checkpoint.hpp"
#include "systems/crowd/decomposition.hpp"
#include "systems/crowd/distributed.hpp"
#include "systems/crowd/person_state.hpp"
#include "systems/crowd/run.hpp"
#include "systems/crowd/thread_comm.hpp"

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

io::Scene scene(const std::string& name) {
  return io::read_scene(std::filesystem::path(SIMHUMAN_SOURCE_DIR) / "data" / "scenes" / name);
}

std::uint64_t hash_of(const CrowdRun& r) { return people_hash(r.person_hashes(), r.stats()); }

// The ids of the people in a run, ascending.
std::vector<std::uint32_t> ids_of(const CrowdRun& r) {
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = 0; i < r.people().size(); ++i)
    if (r.people()[i] != ecs::null_entity && r.world().alive(r.people()[i])) ids.push_back(i);
  return ids;
}

}  // namespace

TEST(Decomposition, BisectionTilesThePlaneWithEvenShares) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> x(-15, 15), z(-10, 10);
  std::vector<glm::vec2> p(1001);
  for (glm::vec2& q : p) q = {x(rng), z(rng)};
  for (int parts = 1; parts <= 7; ++parts) {
    const Decomposition d = Decomposition::bisect(p, parts);
    ASSERT_EQ(d.size(), parts);
    std::vector<std::uint64_t> count(static_cast<std::size_t>(parts), 0);
    for (const glm::vec2 q : p) {
      int inside = 0;
      for (const Region& r : d.regions()) inside += r.contains(q) ? 1 : 0;
      ASSERT_EQ(inside, 1) << parts << " parts";
      const int o = d.owner(q);
      ++count[static_cast<std::size_t>(o)];
      EXPECT_EQ(d.distance(o, q), 0.0f);
    }
    const auto [lo, hi] = std::minmax_element(count.begin(), count.end());
    EXPECT_LE(*hi - *lo, 2u) << parts << " parts";
    EXPECT_LE(imbalance(count), 1.01) << parts << " parts";
    // Far points belong somewhere too, and are far from the other regions.
    for (const glm::vec2 q : {glm::vec2(1e6f, 0), glm::vec2(-1e6f, -1e6f), glm::vec2(0, 1e7f)}) {
      const int o = d.owner(q);
      EXPECT_TRUE(d.regions()[static_cast<std::size_t>(o)].contains(q));
    }
    EXPECT_NO_THROW(Decomposition::from_regions(d.regions()));
  }
  // The same points give the same regions (every process computes its own).
  const Decomposition a = Decomposition::bisect(p, 4), b = Decomposition::bisect(p, 4);
  for (std::size_t r = 0; r < 4; ++r) {
    EXPECT_EQ(a.regions()[r].lo, b.regions()[r].lo);
    EXPECT_EQ(a.regions()[r].hi, b.regions()[r].hi);
  }
}

TEST(Decomposition, DegenerateInputsAndBadRegions) {
  // Everyone on one spot, nobody at all, NaN: still regions that tile the plane.
  const std::vector<glm::vec2> same(50, glm::vec2(1, 2));
  for (const auto& pts : {same, std::vector<glm::vec2>{}, std::vector<glm::vec2>{glm::vec2(NAN, 0), glm::vec2(0, 0)}}) {
    const Decomposition d = Decomposition::bisect(pts, 3);
    EXPECT_NO_THROW(Decomposition::from_regions(d.regions()));
  }
  EXPECT_THROW(Decomposition::bisect(same, 0), std::invalid_argument);
  // Two regions that overlap, and a gap.
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_THROW(Decomposition::from_regions(
                   {{glm::vec2(-inf), glm::vec2(1, inf)}, {glm::vec2(0, -inf), glm::vec2(inf)}}),
               std::invalid_argument);
  EXPECT_THROW(Decomposition::from_regions(
                   {{glm::vec2(-inf), glm::vec2(0, inf)}, {glm::vec2(1, -inf), glm::vec2(inf)}}),
               std::invalid_argument);
  EXPECT_THROW(Decomposition::from_regions({}), std::invalid_argument);
}

// Every person taken out of the world as bytes and put back (in reverse id order,
// so the storage order is new) walks on exactly as if nothing had happened: the
// people end as in an untouched run. This is what a migration does to a person,
// and it needs the crowd's systems not to depend on where a person is stored.
TEST(PersonState, EveryoneRewrittenMidStepWalksOnTheSame) {
  const io::Scene s = scene("evacuation.json");
  CrowdRunOptions o;
  o.threads = 1;
  CrowdRun a(s, o), b(s, o);
  a.run_for(30);
  b.run_for(30);
  ASSERT_EQ(hash_of(a), hash_of(b));
  std::vector<std::uint32_t> ids = ids_of(b);
  ASSERT_GT(ids.size(), 200u);
  std::size_t mid_step = 0;
  for (const std::uint32_t id : ids)
    if (const Walker* w = b.world().try_get<Walker>(b.people()[id]); w && w->phase > 0.1f && w->phase < 0.9f)
      ++mid_step;
  EXPECT_GT(mid_step, 20u) << "people between footfalls, whose step under way must survive";
  std::vector<Bytes> records;
  for (const std::uint32_t id : ids) {
    ByteWriter w;
    b.release(id, w);
    records.push_back(w.bytes());
  }
  EXPECT_EQ(b.remaining(), 0u);
  for (std::size_t k = records.size(); k-- > 0;) {
    ByteReader r(records[k], "test record");
    b.adopt(r);
    EXPECT_TRUE(r.done());
  }
  EXPECT_EQ(hash_of(a), hash_of(b)) << "a record read back is the same person";
  a.run_for(20);
  b.run_for(20);
  EXPECT_EQ(hash_of(a), hash_of(b));
  EXPECT_EQ(a.stats().left, b.stats().left);
  EXPECT_EQ(a.stats().overlaps_deeper_than_1cm, b.stats().overlaps_deeper_than_1cm);
  EXPECT_GT(a.stats().left, 5u);  // people left in between (walkers at doors are slow, docs/crowds.md §8)
}

TEST(PersonState, TruncatedOrForeignRecordsAreRefusedAndChangeNothing) {
  const io::Scene s = scene("crowd/head_on.json");
  CrowdRunOptions o;
  o.threads = 1;
  CrowdRun r(s, o);
  r.run_for(2);
  ByteWriter w;
  r.release(0, w);
  const Bytes good = w.bytes();
  const std::size_t entities = r.world().size();
  for (const std::size_t keep : {std::size_t{0}, std::size_t{1}, std::size_t{7}, good.size() / 2, good.size() - 1}) {
    const Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(keep));
    ByteReader in(cut, "record cut at " + std::to_string(keep));
    try {
      r.adopt(in);
      FAIL() << "a record cut at byte " << keep << " was read";
    } catch (const PersonStateError& e) {
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("record cut at"), std::string::npos) << e.what();
    }
    EXPECT_EQ(r.world().size(), entities);
  }
  // A NaN where the person stands (CrowdMotion.position, after the template,
  // the locomotion and the crowd member's 43 bytes).
  Bytes nan = good;
  const float bad_x = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + 46, &bad_x, sizeof bad_x);
  ByteReader with_nan(nan, "record with a NaN");
  try {
    r.adopt(with_nan);
    ADD_FAILURE() << "a NaN position was read";
  } catch (const PersonStateError& e) {
    EXPECT_NE(std::string(e.what()).find("CrowdMotion.position: not a finite number"), std::string::npos) << e.what();
  }
  EXPECT_EQ(r.world().size(), entities);
  // A path whose re-plan failed: its corners cleared, its next corner left past
  // them (navigation clamps it). Found by a 120 s run over two processes.
  {
    NavPath& path = r.world().get<NavPath>(r.people()[1]);
    path.corners.clear();
    path.next = 3;
    ByteWriter w1;
    r.release(1, w1);
    ByteReader in(w1.bytes(), "record of a failed re-plan");
    const ecs::Entity e = r.adopt(in);
    EXPECT_EQ(r.world().get<NavPath>(e).next, 3u);
    EXPECT_TRUE(r.world().get<NavPath>(e).corners.empty());
  }
  Bytes foreign = good;
  foreign[0] = std::byte{200};  // a body template the run does not have
  ByteReader bad(foreign, "foreign record");
  EXPECT_THROW(r.adopt(bad), PersonStateError);
  ByteReader ok(good, "good record");
  r.adopt(ok);
  ByteReader twice(good, "the same person again");
  EXPECT_THROW(r.adopt(twice), PersonStateError);
  EXPECT_THROW(r.release(77, w), CrowdError);
}

namespace {

// What each rank of a run on threads ended with.
struct RankResult {
  std::uint64_t hash = 0;
  CrowdStats stats;
  DistributedCounters totals;
  Balance balance;
  Checkpoint checkpoint;        ///< rank 0's: the whole crowd at the end
  std::vector<int> neighbours;  ///< the processes it swapped ghosts with at the start
  std::string error;
};

// `ranks` ranks as threads of this test (ThreadCommGroup), each running its share
// of the scene for `seconds`. (Defined between the tests: a test calling it says
// `// uses threads` to run under ThreadSanitizer, see tests/CMakeLists.txt.)
std::vector<RankResult> run_ranks(const io::Scene& s, int ranks, double seconds, const DistributedOptions& d) {
  ThreadCommGroup group(ranks);
  std::vector<RankResult> out(static_cast<std::size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      RankResult& res = out[static_cast<std::size_t>(r)];
      try {
        DistributedCrowd c(s, group.at(r), d);
        res.neighbours = c.neighbours();
        c.run_for(seconds);
        res.hash = c.people_hash();
        res.stats = c.stats();
        res.totals = c.totals();
        res.balance = c.balance();
        if (r == 0)
          res.checkpoint = c.checkpoint();
        else
          (void)c.checkpoint();  // a collective
      } catch (const std::exception& e) {
        res.error = e.what();
      }
    });
  for (std::thread& t : threads) t.join();
  return out;
}

void expect_same_counts(const CrowdStats& m, const CrowdStats& st) {
  EXPECT_EQ(m.people, st.people);
  EXPECT_EQ(m.left, st.left);
  EXPECT_EQ(m.arrived, st.arrived);
  for (std::size_t k = 0; k < st.exits.size(); ++k) EXPECT_EQ(m.exits[k].count, st.exits[k].count) << "exit " << k;
  EXPECT_EQ(m.line_crossings, st.line_crossings);
  EXPECT_EQ(m.overlaps_deeper_than_1cm, st.overlaps_deeper_than_1cm);
  EXPECT_EQ(m.inside_walls, st.inside_walls);
  ASSERT_FALSE(st.inside.empty());
  EXPECT_EQ(m.inside.back().second, st.inside.back().second);
}

}  // namespace

// Three ranks, regions re-cut every 5 s: the same people as one process, and the
// same counts. The evacuation's walkers leave by exits and flee a fire, so every
// kind of person state crosses between ranks.
TEST(Distributed, ThreeRanksEndWithTheSamePeopleAsOneProcess) {
  const io::Scene s = scene("evacuation.json");
  CrowdRunOptions one;
  one.threads = 1;
  CrowdRun single(s, one);
  single.run_for(40);
  DistributedOptions d;
  d.run.threads = 1;
  d.rebalance_interval = 5;
  d.rebalance_threshold = 1.02;  // re-cut at almost every check
  const std::vector<RankResult> res = run_ranks(s, 3, 40, d);
  for (std::size_t r = 0; r < res.size(); ++r) {
    EXPECT_EQ(res[r].error, "") << "rank " << r;
    EXPECT_EQ(res[r].hash, hash_of(single)) << "rank " << r;
  }
  expect_same_counts(res[0].stats, single.stats());
  EXPECT_GT(res[0].totals.migrations, 10u);
  EXPECT_GT(res[0].totals.ghosts, 0u);
  EXPECT_GE(res[0].totals.rebalances, 1u);
  EXPECT_LE(res[0].balance.last, res[0].balance.worst + 1e-9);
}

// The same on a small crowd of points, two ranks with two threads each (under
// ThreadSanitizer in CI).
TEST(Distributed, TwoRanksOfTwoThreadsEndAsOneProcess) {  // uses threads
  const io::Scene s = scene("crowd/crossing_90.json");
  CrowdRunOptions one;
  one.threads = 2;
  one.walkers = false;
  CrowdRun single(s, one);
  single.run_for(15);
  DistributedOptions d;
  d.run.threads = 2;
  d.run.walkers = false;
  const std::vector<RankResult> res = run_ranks(s, 2, 15, d);
  for (std::size_t r = 0; r < res.size(); ++r) {
    EXPECT_EQ(res[r].error, "") << "rank " << r;
    EXPECT_EQ(res[r].hash, hash_of(single)) << "rank " << r;
  }
  expect_same_counts(res[0].stats, single.stats());
  EXPECT_GT(res[0].totals.migrations, 0u);
}

TEST(Distributed, ARankThatStopsAnsweringIsNamed) {  // uses threads
  ThreadCommGroup group(3, 0.3);
  std::string error;
  std::thread answering([&] {
    std::uint64_t v[1] = {1};
    try {
      group.at(1).sum(v, "a test sum");
    } catch (const CommError&) {
    }
  });
  try {
    std::uint64_t v[1] = {1};
    group.at(0).sum(v, "a test sum");
  } catch (const CommError& e) {
    error = e.what();
  }
  answering.join();
  EXPECT_NE(error.find("endpoint 2"), std::string::npos) << error;
  EXPECT_NE(error.find("a test sum"), std::string::npos) << error;
  EXPECT_EQ(error.find("endpoint 1 "), std::string::npos) << "endpoint 1 did answer: " << error;
}

TEST(Distributed, TheHaloCoversEveryNeighbourhoodTheSystemsRead) {
  CrowdSettings s;
  EXPECT_GE(halo_width(s, 1.6f), s.orca.neighbour_distance);
  EXPECT_GE(halo_width(s, 1.6f), 2.0f + s.brake_time * 1.6f);
  s.orca.neighbour_distance = 2;
  EXPECT_GE(halo_width(s, 3.0f), 2.0f + s.brake_time * 3.0f);
}

// A run saved part-way and resumed ends as the uninterrupted one, whatever the
// number of processes that wrote the checkpoint and that read it.
TEST(Checkpoint, ResumedRunsEndAsTheUninterruptedOnAnyNumberOfProcesses) {
  const io::Scene s = scene("evacuation.json");
  CrowdRunOptions one;
  one.threads = 1;
  CrowdRun whole(s, one);
  whole.run_for(36);
  const std::uint64_t expected = hash_of(whole);

  CrowdRun first(s, one);
  first.run_for(18);
  const Checkpoint c = parse_checkpoint(checkpoint_bytes(first.checkpoint()), "one process at 18 s");
  EXPECT_EQ(c.ids.size(), first.remaining());
  EXPECT_DOUBLE_EQ(c.time(), 18.0);
  // One process resumes it.
  CrowdRunOptions ro = one;
  ro.resume = &c;
  CrowdRun again(s, ro);
  EXPECT_EQ(hash_of(again), hash_of(first)) << "resumed, before a tick";
  again.run_for(18);
  EXPECT_EQ(hash_of(again), expected);
  expect_same_counts(again.stats(), whole.stats());
  // Two processes resume it; three write one that one process resumes.
  DistributedOptions d;
  d.run.threads = 1;
  d.resume = &c;
  const std::vector<RankResult> two = run_ranks(s, 2, 18, d);
  for (const RankResult& r : two) EXPECT_EQ(r.hash, expected) << r.error;
  expect_same_counts(two[0].stats, whole.stats());
  d.resume = nullptr;
  const std::vector<RankResult> three = run_ranks(s, 3, 18, d);
  ASSERT_EQ(three[0].error, "");
  const Checkpoint c3 = parse_checkpoint(checkpoint_bytes(three[0].checkpoint), "three processes at 18 s");
  EXPECT_EQ(checkpoint_bytes(c3), checkpoint_bytes(c)) << "the same crowd gives the same file, however it was split";
  ro.resume = &c3;
  CrowdRun after_three(s, ro);
  after_three.run_for(18);
  EXPECT_EQ(hash_of(after_three), expected);
}

TEST(Checkpoint, DamagedTruncatedForeignOrMismatchedFilesAreRefused) {
  const io::Scene s = scene("crowd/head_on.json");
  CrowdRunOptions o;
  o.threads = 1;
  CrowdRun r(s, o);
  r.run_for(3);
  const Bytes good = checkpoint_bytes(r.checkpoint());
  auto refused = [&](const Bytes& b, const std::string& want) {
    try {
      (void)parse_checkpoint(b, "test.ckpt");
      ADD_FAILURE() << "accepted; expected an error with '" << want << "'";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find("test.ckpt"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  };
  for (const std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{12}, good.size() / 3, good.size() - 1})
    refused(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(keep)),
            keep < 8 ? "truncated" : (keep < 20 ? "truncated" : "damaged or truncated"));
  Bytes flipped = good;
  flipped[good.size() / 2] ^= std::byte{1};
  refused(flipped, "damaged");
  Bytes magic = good;
  magic[0] = std::byte{'X'};
  refused(magic, "not a simhuman crowd checkpoint");
  Bytes version = good;
  version[8] = std::byte{9};
  refused(version, "version 9");
  // Well formed, but of another scene, or moving its people otherwise.
  const Checkpoint c = parse_checkpoint(good, "head_on.ckpt");
  CrowdRunOptions other = o;
  other.resume = &c;
  try {
    CrowdRun wrong(scene("crowd/crossing_90.json"), other);
    ADD_FAILURE() << "a checkpoint of head_on resumed the crossing";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("another scene"), std::string::npos) << e.what();
  }
  other.walkers = false;
  try {
    CrowdRun points(s, other);
    ADD_FAILURE() << "a checkpoint of walkers resumed as points";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("as walkers"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_checkpoint("/nonexistent/x.ckpt"), CheckpointError);
}

// A replica that only draws (the first process of a distributed crowd filming)
// shows the people where and as they are: the same joint transforms as the run's,
// the people who left gone, the plan at the same time.
TEST(Replica, ShowsThePeopleAsTheRunPosedThem) {
  const io::Scene s = scene("evacuation.json");
  CrowdRunOptions o;
  o.threads = 1;
  CrowdRun run(s, o);
  o.select = [](std::span<const Placement>) { return std::vector<std::uint32_t>{}; };
  CrowdRun replica(s, o);
  EXPECT_EQ(replica.remaining(), 0u) << "a selection of nobody spawns nobody";
  for (const double until : {2.0, 30.0}) {
    run.run_for(until - run.time());
    const std::vector<PersonPose> poses = run.poses();
    replica.show(poses, run.world().resource<ecs::Time>().fixed_tick);
    EXPECT_DOUBLE_EQ(replica.time(), run.time());
    EXPECT_EQ(replica.scene().fires.size(), run.scene().fires.size());
    std::size_t shown = 0;
    for (const PersonPose& p : poses) {
      const ecs::Entity a = run.people()[p.id], b = replica.people()[p.id];
      ASSERT_NE(b, ecs::null_entity);
      const Person& pa = run.world().get<Person>(a);
      const Person& pb = replica.world().get<Person>(b);
      for (std::size_t j = 0; j < pa.joints.size(); ++j)
        ASSERT_EQ(run.world().get<JointTransform>(pa.joints[j]).world,
                  replica.world().get<JointTransform>(pb.joints[j]).world)
            << "person " << p.id << " joint " << j;
      ++shown;
    }
    EXPECT_EQ(shown, run.remaining());
    std::size_t drawn = 0;
    for (const ecs::Entity e : replica.people()) drawn += e != ecs::null_entity ? 1 : 0;
    EXPECT_EQ(drawn, run.remaining()) << "the people who left are gone from the replica too";
  }
  EXPECT_GT(run.stats().left, 0u);
  std::vector<PersonPose> bad = run.poses();
  bad[0].angles.pop_back();
  EXPECT_THROW(replica.show(bad, 1800), CrowdError);
}

// Processes talk only to those whose regions lie near theirs: along a 50 m hallway
// cut in three, the two ends do not swap ghosts, and the crowd still ends as one
// process's.
TEST(Distributed, OnlyNeighbouringRegionsSwapGhosts) {  // uses threads
  const io::Scene s = scene("crowd/hallway_200.json");
  DistributedOptions d;
  d.run.threads = 1;
  d.run.walkers = false;
  d.rebalance_interval = 0;  // keep the first cut
  const std::vector<RankResult> res = run_ranks(s, 3, 10, d);
  for (const RankResult& r : res) ASSERT_EQ(r.error, "");
  // The three regions lie along the hallway; the middle one touches both others.
  std::size_t ends = 0;
  for (const RankResult& r : res) ends += r.neighbours.size() == 1 ? 1 : 0;
  EXPECT_EQ(ends, 2u) << "two end regions with one neighbour each";
  CrowdRunOptions one;
  one.threads = 1;
  one.walkers = false;
  CrowdRun single(s, one);
  single.run_for(10);
  for (const RankResult& r : res) EXPECT_EQ(r.hash, hash_of(single));
}
