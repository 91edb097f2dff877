// The OpenGL 3.3 core renderer (simhuman::render): the room (a tiled floor and four
// walls) or a crowd's floor plan (walls and obstacles extruded, exits, fires, closed
// doors; Stage::plan), the humans of an ECS world with per-face colours and smooth per-vertex
// normals, the balls, Phong shading from several point lights, planar shadows of
// humans and balls on the floor (the dissertation's projection, from the first
// light), and, on request, the bounding cylinders in wireframe and the normals.
//
// Built for crowds of thousands. Each body mesh (and each of its mesh levels of
// detail, BodyAsset::mesh_lods) is uploaded once (rest positions, normals, skinning
// weights, indices, face colours) and shared by every human of that body. A frame
// culls every human against the view frustum (a bounding sphere from its joints),
// and its shadow against the frustum too, picks a mesh level by distance to the
// eye (FrameOptions::lod_distances), stages the joint matrices of the humans that
// are seen (three rows, 48 bytes per joint) in one texture buffer, uploaded once,
// and draws each body and level with one instanced draw for the lit pass and one
// for the shadows; per instance only a palette offset and a colour tint
// (Appearance) travel, in an instance buffer. No GL object is made per human, and
// the renderer keeps about a kilobyte per human on the CPU (Renderer::stats). The
// vertex shader skins with the same linear-blend weights as systems::skin_vertices;
// FrameOptions::gpu_skinning = false skins on the CPU instead (the reference path,
// one draw per human).
//
//   render::HeadlessContext gl;        // or a window's context
//   render::Renderer r;
//   render::Image img = r.render(world, stage, view, {}, 1280, 720);
//   render::write_png(img, "out.png");
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include <glm/vec2.hpp>

#include "components/body_asset.hpp"
#include "components/floor_plan.hpp"
#include "components/skin.hpp"
#include "ecs/world.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/image.hpp"

namespace simhuman::render {

struct Light {
  glm::vec3 position{0.0f, 2.8f, 0.0f};  ///< metres, world space; directional: the direction towards the light
  glm::vec3 color{1.0f};                 ///< linear RGB
  float intensity = 1;
  /// A sun: parallel rays from `position`'s direction, no fall-off with distance (a
  /// point light's 1 / (1 + 0.02 d²) leaves the far half of a 30 m plan dark).
  bool directional = false;
};

/// A burning disc on the floor (a crowd's fire at its present radius).
struct FloorFire {
  glm::vec2 centre{0.0f};  ///< plan coordinates (x, z)
  float radius = 0;        ///< m
};

/// A closed door or exit: a panel across the segment a..b (plan coordinates).
struct ClosedDoor {
  glm::vec2 a{0.0f}, b{0.0f};
  bool exit = false;  ///< an exit (drawn red) rather than a door (brown)
};

/// What surrounds the humans: the room, or a crowd's floor plan, and the lights.
struct Stage {
  float half_x = 4, half_z = 4, height = 3;                             ///< floor y = 0, walls at ±half_x, ±half_z
  std::vector<Light> lights{Light{}};                                   ///< up to 8 used; the first casts the shadows
  glm::vec3 floor_a{0.55f, 0.5f, 0.42f}, floor_b{0.42f, 0.38f, 0.31f};  ///< floor tiles
  glm::vec3 wall{0.42f, 0.46f, 0.52f};
  glm::vec3 sky{0.08f, 0.09f, 0.11f};  ///< clear colour
  float ambient = 0.25f;
  /// A crowd's floor plan, drawn instead of the room's four walls: the floor tiled
  /// over the plan's bounds (walkable floor in the tile colours, the rest darker),
  /// every wall segment and obstacle extruded (walls `plan_wall_height`, obstacles
  /// `obstacle_height`), each exit a green patch; doors are the gaps between walls.
  /// Static: built into one vertex buffer the first time a plan is drawn (again only
  /// when the pointer or the heights change).
  std::shared_ptr<const FloorPlan> plan;
  float plan_wall_height = 2.6f, obstacle_height = 0.8f;
  glm::vec3 plan_wall{0.78f, 0.76f, 0.72f}, obstacle{0.5f, 0.34f, 0.2f}, exit_patch{0.15f, 0.75f, 0.25f};
  glm::vec3 ground{0.2f, 0.21f, 0.22f};  ///< floor tiles outside the walkable floor
  /// What changes while a crowd runs, drawn per frame: fires as red-orange discs
  /// on the floor, closed doors and exits as panels.
  std::vector<FloorFire> fires;
  std::vector<ClosedDoor> closed;
};

/// The triangles of a plan's static mesh (Stage::plan), as the renderer builds it:
/// what the tests count. Walls and obstacles: top and sides of each solid polygon.
struct PlanMeshCounts {
  std::size_t floor_triangles = 0;  ///< the tiles
  std::size_t patch_triangles = 0;  ///< exit patches
  std::size_t solid_triangles = 0;  ///< walls and obstacles
  std::size_t solids = 0;           ///< solid polygons extruded
};
PlanMeshCounts plan_mesh_counts(const Stage& stage);
/// The box the plan's drawn floor covers (its floor's bounds with a margin), x and z.
PlanBounds plan_floor_bounds(const FloorPlan& plan);

struct FrameOptions {
  bool shadows = true;
  bool cylinders = false;    ///< also on when View::show_cylinders (debug camera)
  bool normals = false;      ///< short lines along the skinned vertex normals
  bool gpu_skinning = true;  ///< false: skin on the CPU (systems::skin_vertices) and upload
  SkinMode skin_mode = SkinMode::linear_blend;
  /// Mesh levels of detail by distance (metres, ascending): a human whose centre is
  /// farther than lod_distances[i] from the eye is drawn, shadow included, with its
  /// body's mesh_lods[i] (or the coarsest level it has). At 12 m a standing human is
  /// about 120 pixels tall in a 720-pixel image with the default field of view, where
  /// the reduced bodies (a fifth of the triangles) look the same. Empty: full meshes.
  std::vector<float> lod_distances{12.0f};
  /// false: draw every human (and shadow) whether or not it is in view.
  bool culling = true;
  /// Most joint-matrix texels (RGBA32F) one upload may hold; 0: the driver's
  /// GL_MAX_TEXTURE_BUFFER_SIZE. Beyond it the frame is drawn in several uploads
  /// (for drivers with small limits; the tests use it to exercise that path).
  std::uint32_t max_palette_texels = 0;
  /// Most human triangles queued to the driver before the renderer waits for the
  /// oldest to be drawn (instanced draws are split in runs of half as many, each
  /// followed by a fence). A software rasteriser such as Mesa's llvmpipe bins every
  /// queued triangle in memory, up to 64 scenes of 36 MB when its threads fall
  /// behind, so there this bounds the memory a crowd takes; a GPU needs no bound.
  /// 0: automatic (100,000 on a software rasteriser, none on a GPU); SIZE_MAX: none.
  std::size_t max_triangles_in_flight = 0;
};

/// What the last frame did with the humans (Renderer::stats).
struct FrameStats {
  static constexpr int kMaxLods = 4;  ///< levels counted separately in `drawn_per_lod` (deeper ones in the last)
  std::size_t humans = 0;             ///< persons with a body and joints in the world
  std::size_t drawn = 0;              ///< humans drawn (lit pass)
  std::size_t culled = 0;             ///< humans outside the view frustum, not drawn
  std::size_t shadows_drawn = 0;      ///< shadows drawn (some of humans out of view)
  std::array<std::size_t, kMaxLods> drawn_per_lod{};  ///< drawn humans by mesh level (0 = full)
  std::size_t meshes = 0;         ///< body meshes drawn (bodies x levels seen): a GPU's lit draw calls
  std::size_t shadow_meshes = 0;  ///< body meshes whose shadows are drawn: a GPU's shadow draw calls
  std::size_t draws = 0;          ///< draw calls for the humans' lit pass (meshes, or more in runs)
  std::size_t shadow_draws = 0;   ///< draw calls for their shadows
  std::size_t triangles = 0;      ///< human triangles submitted, lit and shadow passes
  std::size_t vertices = 0;       ///< human vertices submitted (vertex shader runs), lit and shadow passes
  std::size_t uploads = 0;        ///< joint-matrix uploads (1 unless max_palette_texels splits the frame)
  std::size_t waits = 0;          ///< waits for queued triangles (max_triangles_in_flight)
  std::size_t upload_bytes = 0;   ///< bytes of joint matrices and instance data sent to the GPU
  /// Bytes of CPU memory the renderer holds for its per-frame staging (capacity of
  /// the joint rows, instance records and lists): what it keeps per human.
  std::size_t staging_bytes = 0;
  /// What the humans cost the CPU before any is drawn: culling, levels of detail,
  /// staging and handing the upload to the driver, whatever the GPU. Wall-clock
  /// milliseconds, and the thread's CPU milliseconds (less on a loaded machine).
  double gather_ms = 0, gather_cpu_ms = 0;
};

class Renderer {
 public:
  /// Needs a current OpenGL 3.3 core context (instanced arrays, texture buffers);
  /// throws std::runtime_error if the shaders do not build.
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
  /// Bodies uploaded so far (one per distinct body mesh, level of detail and skin mode).
  std::size_t bodies_uploaded() const;
  /// What the last draw() or render() did with the humans.
  const FrameStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simhuman::render
