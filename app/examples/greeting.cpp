// A new simulation composed from the framework's plugins plus one system of its
// own: people who meet turn their heads to each other and wave.
//
//   greeting [DATA_DIR]     (default: the source tree's data/)
//
// Two pairs walk past each other across the room (steering plugin: go_to). The
// example's own `greet` system, in the Plan set, notices someone within 2.2 m ahead,
// keeps its head on theirs (the posing plugin's look-at) and waves once (a keyframe
// clip through the posing plugin's keyframe system), and sends a Greeted event the
// program counts. It exits non-zero unless everyone greeted the one they passed and
// arrived where they were going.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "app/sim/simulation.hpp"
#include "components/events.hpp"
#include "components/keyframe.hpp"
#include "systems/keyframe.hpp"
#include "systems/plugins.hpp"

using namespace simhuman;

namespace {

/// On a person: whom it has greeted, and whom it is looking at now.
struct Greeter {
  std::vector<ecs::Entity> greeted;
  float range = 2.2f;  ///< m: someone nearer than this, ahead, is met
};
/// Sent when a person starts to wave at another.
struct Greeted {
  ecs::Entity from, to;
  double time = 0;
};
/// One wave clip per body (shared assets, made at set-up).
struct WaveClips {
  std::map<const BodyAsset*, std::shared_ptr<const KeyframeClip>> by_body;
};

std::shared_ptr<const KeyframeClip> wave_clip(const BodyModel& body) {
  // Right arm up and out, the hand swinging from side to side, then back down.
  auto pose = [&](const char* name, float hand) {
    return systems::make_pose(body, Posture{name,
                                            {{"Right_Shoulder", {-2.4f, 0.0f, -0.35f}},
                                             {"Right_Forearm", {-0.7f, 0.0f, 0.0f}},
                                             {"Right_Hand", {0.0f, 0.0f, hand}}}});
  };
  auto down = systems::make_pose(
      body, Posture{"down", {{"Right_Shoulder", {0, 0, 0}}, {"Right_Forearm", {0, 0, 0}}, {"Right_Hand", {0, 0, 0}}}});
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "wave";
  clip->keys = {{pose("up", 0.0f), 0.5f},    {pose("left", 0.4f), 0.25f},   {pose("right", -0.4f), 0.25f},
                {pose("left", 0.4f), 0.25f}, {pose("right", -0.4f), 0.25f}, {down, 0.6f}};
  return clip;
}

// The example's own system: typed access only, so the scheduler can check it.
void greet(
    ecs::Query<Greeter, const RootTransform, const Person, ecs::Opt<LookAt>, ecs::Opt<const KeyframePlayer>> people,
    ecs::Query<const JointTransform> joints, ecs::Res<const WaveClips> clips, ecs::Res<const ecs::Time> time,
    ecs::EventWriter<Greeted> out, ecs::Commands cmd) {
  struct Seen {
    ecs::Entity e;
    glm::vec3 at, head;
  };
  std::vector<Seen> everyone;
  people.each([&](ecs::Entity e, Greeter&, const RootTransform& r, const Person& p, LookAt*, const KeyframePlayer*) {
    const auto head = static_cast<std::size_t>(p.body->roles.head);
    const JointTransform* t = joints.try_get<const JointTransform>(p.joints[head]);
    const glm::vec3 eyes = t ? glm::vec3(t->world * glm::vec4(p.body->model.joints[head].centre, 1.0f))
                             : r.translation + glm::vec3(0, 1.6f, 0);
    everyone.push_back({e, r.translation, eyes});
  });
  people.each(
      [&](ecs::Entity me, Greeter& g, const RootTransform& r, const Person& p, LookAt* look, const KeyframePlayer* kp) {
        const glm::vec3 ahead(std::sin(r.heading), 0, std::cos(r.heading));
        const Seen* met = nullptr;
        for (const Seen& o : everyone) {
          const glm::vec3 d = o.at - r.translation;
          const float dist = glm::length(d);
          if (o.e == me || dist > g.range || dist < 1e-3f) continue;
          if (glm::dot(d / dist, ahead) > -0.2f && (!met || dist < glm::length(met->at - r.translation))) met = &o;
        }
        if (!met) {
          if (look) cmd->remove<LookAt>(me);  // the head goes back to looking where it walks
        } else if (look) {
          look->target = met->head;
        } else {
          cmd->add(me, LookAt{met->head});
        }
        if (met && std::find(g.greeted.begin(), g.greeted.end(), met->e) == g.greeted.end() && !kp) {
          g.greeted.push_back(met->e);
          KeyframePlayer wave;
          wave.clip = clips->by_body.at(p.body.get());  // starts from the joints as they are
          cmd->add(me, std::move(wave));
          out.send({me, met->e, time->sim_time});
        }
        if (kp && kp->finished) cmd->remove<KeyframePlayer>(me);
      });
}

}  // namespace

int main(int argc, char** argv) try {
  const std::filesystem::path data = argc > 1 ? argv[1] : SIMHUMAN_EXAMPLE_DATA_DIR;
  // Everything but the ball game: nobody here plays with a ball.
  SimulationOptions options;
  options.strict = true;  // our system must not be ambiguous with any of theirs
  for (auto& plugin : systems::default_plugins())
    if (plugin->name() != "agents") options.plugins.push_back(plugin);
  Simulation sim(options);

  // Two pairs, each walking past the other 0.8 m apart; the second sets off when the
  // first has arrived, and each pair stays out of the other's range.
  struct Walk {
    const char* model;
    glm::vec3 from, to;
  };
  const std::vector<Walk> walks = {{"man.dat", {-3, 0, -0.4f}, {3, 0, -0.4f}},
                                   {"woman.dat", {3, 0, 0.4f}, {-3, 0, 0.4f}},
                                   {"woman.dat", {-0.4f, 0, -3.5f}, {-0.4f, 0, 3.5f}},
                                   {"man.dat", {0.4f, 0, 3.5f}, {0.4f, 0, -3.5f}}};
  std::vector<ecs::Entity> people;
  WaveClips clips;
  for (const Walk& w : walks) {
    const glm::vec3 d = w.to - w.from;
    const ecs::Entity h = sim.add_human(data / w.model, w.from, std::atan2(d.x, d.z));
    sim.world().add<Greeter>(h);
    const auto& body = sim.world().get<Person>(h).body;
    if (!clips.by_body.count(body.get())) clips.by_body[body.get()] = wave_clip(body->model);
    people.push_back(h);
  }
  sim.world().emplace_resource<WaveClips>(std::move(clips));
  sim.app().add_event<Greeted>();
  sim.scheduler().add("greet", ecs::Stage::FixedUpdate, greet).in_set(systems::sets::plan);

  int greeted = 0, arrived = 0;
  sim.on<Greeted>([&](const Greeted& g) {
    ++greeted;
    std::printf("%5.1f s: %u waves at %u\n", g.time, g.from.index, g.to.index);
  });
  sim.on<GoalReached>([&](const GoalReached&) { ++arrived; });
  for (int i = 0; i < 2; ++i) sim.go_to(people[i], walks[i].to);
  sim.step(9.0);
  for (int i = 2; i < 4; ++i) sim.go_to(people[i], walks[i].to);
  sim.step(12.0);
  // Each greeted exactly the one it passed.
  bool pairs_right = true;
  for (int i = 0; i < 4; ++i) {
    const auto& g = sim.world().get<Greeter>(people[i]).greeted;
    pairs_right = pairs_right && g.size() == 1 && g[0] == people[i ^ 1];
  }
  std::printf("%d greetings, %d of 4 arrived\n", greeted, arrived);
  const bool ok = pairs_right && arrived == 4;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "greeting: %s\n", e.what());
  return 2;
}
