// Tests for the composition side of ecs/scheduler.hpp: system sets and ordering
// between them, run conditions, switching systems and sets off, removing systems,
// ambiguities over sets, Local state, const World& systems, and what happens when
// a system throws (named, same state on 1 and N threads).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "components/motion.hpp"
#include "ecs/scheduler.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Log {
  std::vector<std::string> calls;
};
struct Flag {
  bool on = false;
};
std::size_t at(const std::vector<std::string>& v, const std::string& s) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), s) - v.begin());
}
auto logger(std::string name) {
  return [name](Res<Log> l) { l->calls.push_back(name); };
}
}  // namespace

TEST(SystemSets, SetsOrderTheirMembers) {
  Scheduler s({.threads = 1});
  // Registered in the "wrong" order; the sets put them right.
  s.add("pose", Stage::FixedUpdate, logger("pose")).in_set("posing");
  s.add("walk", Stage::FixedUpdate, logger("walk")).in_set("locomotion");
  s.add("decide", Stage::FixedUpdate, logger("decide")).in_set("deciding");
  s.add("step", Stage::FixedUpdate, logger("step")).in_set("locomotion");
  s.configure_set("locomotion").after("deciding").before("posing");
  s.build();
  const auto o = s.order(Stage::FixedUpdate);
  EXPECT_LT(at(o, "decide"), at(o, "walk"));
  EXPECT_LT(at(o, "decide"), at(o, "step"));
  EXPECT_LT(at(o, "walk"), at(o, "pose"));
  EXPECT_LT(at(o, "step"), at(o, "pose"));
  EXPECT_TRUE(s.has_set("posing"));
  EXPECT_EQ(s.sets_of("walk"), std::vector<std::string>{"locomotion"});
}

TEST(SystemSets, ANewSystemGoesBetweenSetsWithoutNamingTheirSystems) {
  Scheduler s({.threads = 1});
  s.configure_set("b").after("a");
  s.add("a1", Stage::Update, logger("a1")).in_set("a");
  s.add("b1", Stage::Update, logger("b1")).in_set("b");
  s.add("mine", Stage::Update, logger("mine")).after("a").before("b");
  s.build();
  EXPECT_EQ(s.order(Stage::Update), (std::vector<std::string>{"a1", "mine", "b1"}));
}

TEST(SystemSets, NestedSetsInheritOrderAndConditions) {
  World w;
  w.emplace_resource<Log>();
  w.emplace_resource<Flag>();
  Scheduler s({.threads = 1});
  s.configure_set("inner").in_set("outer");
  s.configure_set("outer").after("first").run_if([](Res<const Flag> f) { return f->on; });
  s.add("x", Stage::Update, logger("x")).in_set("inner");
  s.add("f", Stage::Update, logger("f")).in_set("first");
  s.build();
  EXPECT_EQ(s.order(Stage::Update), (std::vector<std::string>{"f", "x"}));
  EXPECT_EQ(s.sets_of("x"), (std::vector<std::string>{"inner", "outer"}));
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, std::vector<std::string>{"f"}) << "outer's condition is false";
  w.resource<Flag>().on = true;
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"f", "f", "x"}));
  EXPECT_EQ(s.stats("x").skipped, 1u);
}

TEST(SystemSets, ContradictionsAndUnknownNamesAreErrors) {
  {
    Scheduler s;
    s.add("a", Stage::Update, [] {}).in_set("A").after("nope");
    EXPECT_THROW(s.build(), Error);
  }
  {
    Scheduler s;
    s.configure_set("A").before("B");
    s.configure_set("B").before("A");
    s.add("a", Stage::Update, [] {}).in_set("A");
    s.add("b", Stage::Update, [] {}).in_set("B");
    EXPECT_THROW(s.build(), Error) << "a cycle between sets";
  }
  {
    Scheduler s;
    s.configure_set("A").before("B");
    s.add("both", Stage::Update, [] {}).in_set("A").in_set("B");
    EXPECT_THROW(s.build(), Error) << "a system before itself";
  }
  {
    Scheduler s;
    s.configure_set("late").before("early");
    s.add("r", Stage::Render, [] {}).in_set("late");
    s.add("f", Stage::FixedUpdate, [] {}).in_set("early");
    EXPECT_THROW(s.build(), Error) << "render cannot run before fixed";
  }
  {
    Scheduler s;
    s.add("x", Stage::Update, [] {});
    EXPECT_THROW(s.configure_set("x"), Error) << "a name is a system or a set, not both";
    s.configure_set("S");
    EXPECT_THROW(s.add("S", Stage::Update, [] {}), Error);
  }
  // A set nobody put a system in may still be ordered against (a plugin was removed).
  Scheduler s;
  s.configure_set("empty");
  s.add("a", Stage::Update, [] {}).after("empty");
  EXPECT_NO_THROW(s.build());
}

TEST(SystemSets, AmbiguitiesNameTheSetsAndCanBeAccepted) {
  Scheduler s({.threads = 1, .strict = true});
  s.add("a", Stage::Update, [](Query<Position>) {}).in_set("A");
  s.add("b", Stage::Update, [](Query<Position>) {}).in_set("B");
  try {
    s.build();
    FAIL() << "strict mode throws";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'a' (in A)"), std::string::npos) << m;
    EXPECT_NE(m.find("'b' (in B)"), std::string::npos) << m;
  }
  s.configure_set("A").ambiguous_with("B");
  EXPECT_NO_THROW(s.build());
  EXPECT_TRUE(s.ambiguities().empty());
  s.set_strict(false);
  EXPECT_NO_THROW(s.build());
}

TEST(RunConditions, ConditionsReadAndTakePartInConflicts) {
  World w;
  w.emplace_resource<Log>();
  Scheduler s({.threads = 1});
  s.add("balls", Stage::Update, logger("balls")).run_if(conditions::any_with<Velocity>());
  s.add("flagged", Stage::Update, logger("flagged")).run_if(conditions::resource_exists<Flag>());
  s.frame(w, 0.01);
  EXPECT_TRUE(w.resource<Log>().calls.empty());
  w.create(Velocity{});
  w.emplace_resource<Flag>();
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"balls", "flagged"}));
  // A condition's reads conflict with another system's writes: ordered and reported.
  s.add("mover", Stage::Update, [](Query<Velocity>) {});
  s.build();
  // balls and flagged both write the Log; balls' condition reads what mover writes.
  ASSERT_EQ(s.ambiguities().size(), 2u);
  EXPECT_EQ(s.ambiguities()[1].first, "balls");
  EXPECT_EQ(s.ambiguities()[1].second, "mover");
  // A condition that writes is refused.
  EXPECT_THROW(s.system("mover").run_if([](Res<Flag>) { return true; }), Error);
}

TEST(RunConditions, SetEnabledSwitchesSystemsAndSetsOff) {
  World w;
  w.emplace_resource<Log>();
  Scheduler s({.threads = 1});
  s.add("a", Stage::Update, logger("a")).in_set("physics");
  s.add("b", Stage::Update, logger("b")).after("a");
  s.set_enabled("physics", false);
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, std::vector<std::string>{"b"}) << "a skipped system's successors run";
  s.set_enabled("physics", true);
  s.set_enabled("b", false);
  EXPECT_FALSE(s.enabled("b"));
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"b", "a"}));
  EXPECT_THROW(s.set_enabled("nope", false), Error);
}

TEST(Scheduler, RemoveTakesASystemOut) {
  World w;
  w.emplace_resource<Log>();
  Scheduler s({.threads = 1});
  s.add("a", Stage::Update, logger("a")).in_set("S");
  s.add("b", Stage::Update, logger("b")).after("S");
  s.frame(w, 0.01);
  EXPECT_TRUE(s.remove("a"));
  EXPECT_FALSE(s.remove("a"));
  EXPECT_FALSE(s.has_system("a"));
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"a", "b", "b"}));
  EXPECT_EQ(s.systems(), std::vector<std::string>{"b"});
}

TEST(Scheduler, LocalStateIsPerSystem) {
  World w;
  w.emplace_resource<Log>();
  Scheduler s({.threads = 1});
  auto count = [](Local<int> n, Res<Log> l) { l->calls.push_back(std::to_string(++*n)); };
  s.add("one", Stage::Update, count);
  s.add("two", Stage::Update, count).after("one");
  s.frame(w, 0.01);
  s.frame(w, 0.01);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"1", "1", "2", "2"}));
}

TEST(Scheduler, ConstWorldSystemsConflictWithWritersOnly) {
  Scheduler s({.threads = 1});
  s.add("draw", Stage::Update, [](const World& w) { (void)w.size(); });
  s.add("reader", Stage::Update, [](Query<const Velocity>) {});
  s.add("writer", Stage::Update, [](Query<Position>) {});
  s.build();
  ASSERT_EQ(s.ambiguities().size(), 1u);
  EXPECT_EQ(s.ambiguities()[0].first, "draw");
  EXPECT_EQ(s.ambiguities()[0].second, "writer");
}

TEST(SystemFailure, TheErrorNamesTheSystem) {
  World w;
  Scheduler s({.threads = 1});
  s.add("physics", Stage::FixedUpdate, [] { throw std::out_of_range("ball index 7"); });
  try {
    s.frame(w, 1.0 / 60);
    FAIL();
  } catch (const SystemError& e) {
    EXPECT_EQ(e.system(), "physics");
    EXPECT_EQ(e.stage(), "fixed");
    EXPECT_STREQ(e.what(), "system 'physics' (fixed): ball index 7");
    EXPECT_THROW(std::rethrow_exception(e.cause()), std::out_of_range);
  }
}

// The defect: a system that spawns, then one that throws. One thread kept the
// spawn for the next run, two threads dropped it.
TEST(SystemFailure, OneAndTwoThreadsEndInTheSameState) {
  for (unsigned threads : {1u, 2u, 3u}) {
    World w;
    w.create(Position{});
    w.emplace_resource<Log>();
    Scheduler s({.threads = threads});
    s.add("spawn", Stage::Update, [](Commands cmd) { cmd->add(cmd->spawn(), Position{}); });
    s.add("fail", Stage::Update, [](Res<Log>) { throw std::runtime_error("boom"); }).after("spawn");
    s.add("after_fail", Stage::Update, logger("after_fail")).after("fail");
    s.add("independent", Stage::Update, [](Query<Velocity>, Local<int> n) { ++*n; });
    EXPECT_THROW(s.frame(w, 0.01), SystemError);
    EXPECT_EQ(w.size(), 1u) << threads << " thread(s): the failed stage's commands are dropped";
    EXPECT_TRUE(w.resource<Log>().calls.empty()) << "a system after the failed one is skipped";
    EXPECT_EQ(s.stats("independent").calls, 1u) << "a system that does not depend on it still runs";
    s.set_enabled("fail", false);
    s.frame(w, 0.01);
    EXPECT_EQ(w.size(), 2u) << threads << " thread(s): nothing left over from the failed run";
  }
}

TEST(SystemFailure, TheFirstFailureInOrderIsReported) {
  for (unsigned threads : {1u, 2u}) {
    World w;
    Scheduler s({.threads = threads});
    s.add("b", Stage::Update, [](Query<Velocity>) { throw std::runtime_error("b"); });
    s.add("a", Stage::Update, [](Query<Position>) { throw std::runtime_error("a"); }).before("b");
    try {
      s.frame(w, 0.01);
      FAIL();
    } catch (const SystemError& e) {
      EXPECT_EQ(e.system(), "a") << threads;
    }
  }
}

TEST(Scheduler, MainThreadSystemsRunOnTheCallersThread) {
  World w;
  Scheduler s({.threads = 3});
  const std::thread::id me = std::this_thread::get_id();
  std::atomic<int> wrong{0}, ran{0};
  for (int i = 0; i < 6; ++i) {
    const bool main = i % 2 == 0;
    static const char* const names[] = {"s0", "s1", "s2", "s3", "s4", "s5"};
    auto b = s.add(names[i], Stage::Update, [&, main](Local<int>) {
      ++ran;
      if (main && std::this_thread::get_id() != me) ++wrong;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    if (main) b.on_main_thread();
  }
  for (int f = 0; f < 20; ++f) s.frame(w, 0.01);
  EXPECT_EQ(ran.load(), 120);
  EXPECT_EQ(wrong.load(), 0);
}

TEST(Scheduler, ASyncPointsCommandsAreSeenLaterInTheSameStage) {
  for (unsigned threads : {1u, 2u}) {
    World w;
    Scheduler s({.threads = threads, .strict = true});
    s.add("spawn", Stage::Update, [](Commands cmd) { cmd->add(cmd->spawn(), Position{}); }).sync_point();
    std::size_t seen = 0;
    s.add("count", Stage::Update, [&](Query<const Position> q) { seen = q.count(); }).after("spawn");
    s.add("other", Stage::Update, [](Query<Velocity>) {});  // unordered: kept apart from the sync point silently
    EXPECT_NO_THROW(s.build());
    s.frame(w, 0.01);
    EXPECT_EQ(seen, 1u) << threads;
    s.frame(w, 0.01);
    EXPECT_EQ(seen, 2u) << threads;
  }
}
