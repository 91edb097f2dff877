// The render plugin (see render_plugin.hpp).
#include "systems/render/render_plugin.hpp"

namespace simhuman::render {

void render_system(const ecs::World& w, ecs::Res<RenderTarget> target) {
  RenderTarget& t = *target;
  if (!t.renderer || t.width <= 0 || t.height <= 0) return;
  if (t.offscreen)
    t.image = t.renderer->render(w, t.stage, t.view, t.options, t.width, t.height);
  else
    t.renderer->draw(w, t.stage, t.view, t.options, t.width, t.height);
  ++t.frames;
}

void RenderPlugin::build(ecs::App& app) {
  app.init_resource<RenderTarget>();
  app.scheduler().add("render.draw", ecs::Stage::Render, render_system).in_set("Draw").on_main_thread();
}

}  // namespace simhuman::render
