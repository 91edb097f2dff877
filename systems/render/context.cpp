// EGL headless context (see context.hpp).
#include "systems/render/context.hpp"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <stdexcept>

namespace simhuman::render {

struct HeadlessContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {
std::string egl_error(const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " (EGL error 0x%04x)", static_cast<unsigned>(eglGetError()));
  return std::string("headless OpenGL: ") + what + buf;
}
}  // namespace

HeadlessContext::HeadlessContext() : impl_(std::make_unique<Impl>()) {
  EGLDisplay d = EGL_NO_DISPLAY;
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless"))
    d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (d == EGL_NO_DISPLAY) d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d == EGL_NO_DISPLAY) throw std::runtime_error(egl_error("no EGL display"));
  EGLint major = 0, minor = 0;
  if (!eglInitialize(d, &major, &minor)) throw std::runtime_error(egl_error("eglInitialize failed"));
  impl_->display = d;
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(egl_error("EGL cannot bind the OpenGL API"));
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  eglChooseConfig(d, config_attribs, &config, 1, &count);
  const EGLint ctx_attribs[] = {
      EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  impl_->context = eglCreateContext(d, count > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctx_attribs);
  if (impl_->context == EGL_NO_CONTEXT) throw std::runtime_error(egl_error("no OpenGL 3.3 core context"));
  if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw std::runtime_error(egl_error("cannot make the context current (surfaceless)"));
}

HeadlessContext::~HeadlessContext() {
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
    // No eglTerminate: the display is shared by the whole process, and Mesa's
    // terminate unloads the driver while leaking a little of it (LeakSanitizer).
  }
}

std::string HeadlessContext::description() const {
  const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return std::string(v ? v : "?") + " / " + (r ? r : "?");
}

}  // namespace simhuman::render
