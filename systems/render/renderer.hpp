// The OpenGL 3.3 core renderer (simhuman::render): the room (a tiled floor and four
// walls), the humans of an ECS world with per-face colours and smooth per-vertex
// normals, the balls, Phong shading from several point lights, planar shadows of
// humans and balls on the floor (the dissertation's projection, from the first
// light), and, on request, the bounding cylinders in wireframe and the normals.
//
// Each body is uploaded once (rest positions, normals, skinning weights, indices,
// face colours) and shared by every human of that body; per human only its joint
// matrices go to the GPU (a texture buffer), and the vertex shader skins with the
// same linear-blend weights as systems::skin_vertices. FrameOptions::gpu_skinning
// = false skins on the CPU instead (the reference path).
//
//   render::HeadlessContext gl;        // or a window's context
//   render::Renderer r;
//   render::Image img = r.render(world, stage, view, {}, 1280, 720);
//   render::write_png(img, "out.png");
#pragma once
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "components/body_asset.hpp"
#include "components/skin.hpp"
#include "ecs/world.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/image.hpp"

namespace simhuman::render {

struct Light {
  glm::vec3 position{0.0f, 2.8f, 0.0f};  ///< metres, world space
  glm::vec3 color{1.0f};                 ///< linear RGB
  float intensity = 1;
};

/// What surrounds the humans: the room and the lights.
struct Stage {
  float half_x = 4, half_z = 4, height = 3;                             ///< floor y = 0, walls at ±half_x, ±half_z
  std::vector<Light> lights{Light{}};                                   ///< up to 8 used; the first casts the shadows
  glm::vec3 floor_a{0.55f, 0.5f, 0.42f}, floor_b{0.42f, 0.38f, 0.31f};  ///< floor tiles
  glm::vec3 wall{0.42f, 0.46f, 0.52f};
  glm::vec3 sky{0.08f, 0.09f, 0.11f};  ///< clear colour
  float ambient = 0.25f;
};

struct FrameOptions {
  bool shadows = true;
  bool cylinders = false;    ///< also on when View::show_cylinders (debug camera)
  bool normals = false;      ///< short lines along the skinned vertex normals
  bool gpu_skinning = true;  ///< false: skin on the CPU (systems::skin_vertices) and upload
  SkinMode skin_mode = SkinMode::linear_blend;
};

class Renderer {
 public:
  /// Needs a current OpenGL 3.3 core context; throws std::runtime_error if the
  /// shaders do not build.
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Draws into the bound framebuffer with viewport (0, 0, width, height).
  void draw(const ecs::World& w, const Stage& stage, const View& view, const FrameOptions& options, int width,
            int height);
  /// Draws offscreen (4x multisampled) and reads the image back.
  Image render(const ecs::World& w, const Stage& stage, const View& view, const FrameOptions& options, int width,
               int height);

  /// The GPU-skinned world positions of a person's vertices (in skin order),
  /// captured with transform feedback: compared with the CPU skin in the tests.
  std::vector<glm::vec3> gpu_skinned_positions(const ecs::World& w, ecs::Entity person,
                                               SkinMode mode = SkinMode::linear_blend);
  /// The skin the renderer uses for a body (made once per body and mode).
  std::shared_ptr<const SkinAsset> skin_for(const std::shared_ptr<const BodyAsset>& body, SkinMode mode);
  /// Bodies uploaded so far (one per distinct body and skin mode).
  std::size_t bodies_uploaded() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simhuman::render
