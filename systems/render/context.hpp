// A headless OpenGL 3.3 core context through EGL (no display needed; Mesa's
// llvmpipe or any GPU driver), for `simhuman render`, video output and tests.
#pragma once
#include <memory>
#include <string>

namespace simhuman::render {

class HeadlessContext {
 public:
  /// Creates the context and makes it current on this thread. Throws
  /// std::runtime_error naming what failed (no EGL display, no GL 3.3 core, ...).
  HeadlessContext();
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;
  /// GL_VERSION and GL_RENDERER, e.g. "4.5 (Core Profile) Mesa 22.3.6 / llvmpipe ...".
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simhuman::render
