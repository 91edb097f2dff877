// Recording a world for glTF export (app/gltf_recorder.hpp).
#include "app/gltf_recorder.hpp"

#include <string>

#include "components/appearance.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/physics.hpp"
#include "systems/skinning.hpp"

namespace simhuman::app {

GltfRecorder::GltfRecorder(const ecs::World& w, std::vector<ecs::Entity> people, std::vector<ecs::Entity> balls)
    : people_(std::move(people)), balls_(std::move(balls)) {
  for (std::size_t i = 0; i < people_.size(); ++i) {
    const Person& p = w.get<Person>(people_[i]);
    auto it = body_of_.find(p.body.get());
    if (it == body_of_.end()) {
      assets_.push_back(p.body);
      skins_.push_back(systems::make_skin(*p.body, SkinMode::linear_blend));
      e_.bodies.push_back({&p.body->model, skins_.back().get()});
      it = body_of_.emplace(p.body.get(), e_.bodies.size() - 1).first;
    }
    io::GltfPerson gp;
    gp.body = it->second;
    gp.name = "person_" + std::to_string(i);
    if (const Appearance* a = w.try_get<Appearance>(people_[i])) gp.tint = a->tint;
    e_.people.push_back(std::move(gp));
  }
  for (std::size_t i = 0; i < balls_.size(); ++i) {
    io::GltfBall b;
    b.name = "ball_" + std::to_string(i);
    if (const RigidBall* rb = w.try_get<RigidBall>(balls_[i])) b.radius = static_cast<float>(rb->radius);
    e_.balls.push_back(b);
  }
  e_.times.clear();
}

void GltfRecorder::sample(const ecs::World& w, double t) {
  e_.times.push_back(static_cast<float>(t));
  for (std::size_t i = 0; i < people_.size(); ++i) {
    io::GltfPerson& gp = e_.people[i];
    if (!w.alive(people_[i]) || !w.has<Person>(people_[i])) {
      gp.angles.push_back(gp.angles.empty() ? std::vector<glm::vec3>(e_.bodies[gp.body].model->joints.size())
                                            : gp.angles.back());
      gp.root.push_back(gp.root.empty() ? RootTransform{} : gp.root.back());
      continue;
    }
    std::vector<glm::vec3> a;
    for (ecs::Entity j : w.get<Person>(people_[i]).joints) a.push_back(w.get<Joint>(j).angles);
    gp.angles.push_back(std::move(a));
    gp.root.push_back(w.get<RootTransform>(people_[i]));
  }
  for (std::size_t i = 0; i < balls_.size(); ++i) {
    io::GltfBall& b = e_.balls[i];
    const BallState* s = w.alive(balls_[i]) ? w.try_get<BallState>(balls_[i]) : nullptr;
    b.position.push_back(s ? glm::vec3(s->position) : (b.position.empty() ? glm::vec3(0.0f) : b.position.back()));
  }
}

}  // namespace simhuman::app
