// Internals shared by the io/bodygen_*.cpp files (not installed API).
#pragma once
#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

#include "io/bodygen.hpp"

namespace simhuman::io::bodygen_detail {

/// Deterministic pseudo-random stream: SplitMix64 (Steele, Lea & Flood 2014),
/// with our own uniform and Box-Muller normal draws so that no
/// implementation-defined std:: distribution is involved.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed ^ 0x5DEECE66D2B79F15ull) {}
  std::uint64_t next();
  double uniform();                     ///< [0, 1)
  double normal();                      ///< N(0, 1)
  double clamped_normal(double limit);  ///< N(0, 1) clamped to ±limit

 private:
  std::uint64_t state_;
};

/// Linear-RGB colours of one individual.
struct Palette {
  glm::vec3 skin, lips, hair, eye_white, iris, shirt, trousers, belt, shoes, sole;
};

/// Everything the mesh builder needs: the public dimensions plus shape details.
struct Anthro {
  BodyParams params;
  BodyDimensions d;
  bool female = false;
  double H = 1.75;  ///< stature
  // Depth (z) layout of the trunk, metres: front / back extent of the skin
  // relative to the coronal reference plane z = 0 (through the hip joints).
  double hip_front = 0, hip_back = 0;      ///< at the trochanters
  double waist_front = 0, waist_back = 0;  ///< at the navel
  double chest_front = 0, chest_back = 0;  ///< at the nipples
  double bust = 0;                         ///< forward projection of the breasts (women) / pectorals
  double buttock = 0;                      ///< backward projection of the buttocks
  double belly = 0;                        ///< forward projection of the lower abdomen
  double natural_waist = 1;                ///< breadth factor at the narrowest waist
  // Lateral (x) positions of the arm axis below the shoulder.
  double upper_arm_x = 0;
  Palette colours;
  bool long_hair = false;
};

Anthro make_anthro(const BodyParams& params);

/// Joint limits (radians, about x, y, z) by joint name; see bodygen_postures.cpp.
void joint_limits(const std::string& joint, glm::vec3& min, glm::vec3& max);

}  // namespace simhuman::io::bodygen_detail
