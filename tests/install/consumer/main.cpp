// Uses the installed simhuman::ecs: create a World, add a component, read it back.
#include <cstdio>

#include "ecs/world.hpp"

namespace {
struct Mass {
  double kg;
};
}  // namespace

int main() {
  simhuman::ecs::World w;
  const simhuman::ecs::Entity e = w.create();
  w.add<Mass>(e, Mass{72.5});
  if (!w.alive(e) || !w.has<Mass>(e) || w.get<Mass>(e).kg != 72.5 || w.size() != 1) {
    std::fprintf(stderr, "consumer: World round trip failed\n");
    return 1;
  }
  std::printf("consumer: ok\n");
  return 0;
}
