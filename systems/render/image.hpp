// RGBA8 images and PNG output.
#pragma once
#include <cstdint>
#include <filesystem>
#include <vector>

#include <glm/vec3.hpp>

namespace simhuman::render {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  ///< row-major, top row first, 4 bytes per pixel
  glm::vec3 pixel(int x, int y) const {
    const std::size_t i = 4 * (static_cast<std::size_t>(y) * width + x);
    return {static_cast<float>(rgba[i]) / 255.0f, static_cast<float>(rgba[i + 1]) / 255.0f,
            static_cast<float>(rgba[i + 2]) / 255.0f};
  }
};

/// Writes a PNG; throws std::runtime_error on failure.
void write_png(const Image& image, const std::filesystem::path& path);

}  // namespace simhuman::render
