// The render plugin: draws the world in the Render stage of every frame, on the
// thread that runs the frame (the one whose OpenGL context is current), through a
// Renderer the host owns (it needs the context to live as long as it does).
//
//   render::HeadlessContext gl;                      // or a window's context
//   render::Renderer renderer;
//   app.add_plugin<render::RenderPlugin>();
//   auto& out = app.world().resource<render::RenderTarget>();
//   out.renderer = &renderer;
//   out.view = render::camera_view(...);             // each frame, before app.frame(dt)
//   app.frame(1.0 / 25);                             // ... steps, then draws into out.image
//
// The system reads the whole world (a const World& system), so it is ordered after
// every system of the Render stage that writes, and runs with nothing writing.
#pragma once
#include <cstdint>
#include <string>

#include "ecs/app.hpp"
#include "systems/render/renderer.hpp"

namespace simhuman::render {

/// What the render plugin draws, how, and where (a resource).
struct RenderTarget {
  Renderer* renderer = nullptr;  ///< not owned; null: nothing is drawn
  Stage stage;
  View view;
  FrameOptions options;
  int width = 1280, height = 720;  ///< pixels
  /// true: render offscreen and read back into `image`; false: draw into the
  /// framebuffer that is bound (a window's).
  bool offscreen = true;
  Image image;               ///< the last offscreen frame
  std::uint64_t frames = 0;  ///< frames drawn
};

class RenderPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "render"; }
  void build(ecs::App& app) override;
};

/// The plugin's system: one frame of the target's view of the world.
void render_system(const ecs::World& w, ecs::Res<RenderTarget> target);

}  // namespace simhuman::render
