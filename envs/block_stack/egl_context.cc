#include "envs/block_stack/egl_context.h"

#include <dlfcn.h>

#include <cstdint>

namespace spirl::envs {
namespace {

// The few EGL 1.5 names used here (values from the Khronos headers), so no EGL headers or
// library are needed at build time.
using EGLDisplay = void*;
using EGLConfig = void*;
using EGLContextHandle = void*;
using EGLint = int32_t;
using EGLBoolean = unsigned int;
using EGLenum = unsigned int;
constexpr EGLint kNone = 0x3038, kRedSize = 0x3024, kGreenSize = 0x3023, kBlueSize = 0x3022,
                 kAlphaSize = 0x3021, kDepthSize = 0x3025, kStencilSize = 0x3026,
                 kRenderableType = 0x3040, kOpenGlBit = 0x0008, kSurfaceType = 0x3033,
                 kPbufferBit = 0x0001;
constexpr EGLenum kOpenGlApi = 0x30A2, kPlatformSurfacelessMesa = 0x31DD;

}  // namespace

struct EglContext::Impl {
  void* library = nullptr;
  EGLDisplay display = nullptr;
  EGLContextHandle context = nullptr;
  EGLBoolean (*terminate)(EGLDisplay) = nullptr;
  EGLBoolean (*destroy_context)(EGLDisplay, EGLContextHandle) = nullptr;
  EGLBoolean (*make_current)(EGLDisplay, void*, void*, EGLContextHandle) = nullptr;

  ~Impl() {
    if (display != nullptr) {
      if (context != nullptr) {
        make_current(display, nullptr, nullptr, nullptr);
        destroy_context(display, context);
      }
      terminate(display);
    }
    // The library stays loaded: Mesa registers process-wide state that must not be unmapped.
  }
};

StatusOr<std::unique_ptr<EglContext>> EglContext::Create() {
  auto impl = std::make_unique<Impl>();
  impl->library = dlopen("libEGL.so.1", RTLD_NOW | RTLD_GLOBAL);
  if (impl->library == nullptr)
    return UnavailableError(std::string("off-screen rendering needs libEGL.so.1: ") + dlerror());
  auto get_proc =
      reinterpret_cast<void* (*)(const char*)>(dlsym(impl->library, "eglGetProcAddress"));
  auto sym = [&](const char* name) -> void* {
    void* p = dlsym(impl->library, name);
    return p != nullptr || get_proc == nullptr ? p : get_proc(name);
  };
  auto get_platform_display = reinterpret_cast<EGLDisplay (*)(EGLenum, void*, const intptr_t*)>(
      sym("eglGetPlatformDisplay"));
  auto initialize =
      reinterpret_cast<EGLBoolean (*)(EGLDisplay, EGLint*, EGLint*)>(sym("eglInitialize"));
  auto choose_config =
      reinterpret_cast<EGLBoolean (*)(EGLDisplay, const EGLint*, EGLConfig*, EGLint, EGLint*)>(
          sym("eglChooseConfig"));
  auto bind_api = reinterpret_cast<EGLBoolean (*)(EGLenum)>(sym("eglBindAPI"));
  auto create_context = reinterpret_cast<EGLContextHandle (*)(
      EGLDisplay, EGLConfig, EGLContextHandle, const EGLint*)>(sym("eglCreateContext"));
  auto get_error = reinterpret_cast<EGLint (*)()>(sym("eglGetError"));
  impl->terminate = reinterpret_cast<EGLBoolean (*)(EGLDisplay)>(sym("eglTerminate"));
  impl->destroy_context =
      reinterpret_cast<EGLBoolean (*)(EGLDisplay, EGLContextHandle)>(sym("eglDestroyContext"));
  impl->make_current = reinterpret_cast<EGLBoolean (*)(EGLDisplay, void*, void*, EGLContextHandle)>(
      sym("eglMakeCurrent"));
  if (!get_platform_display || !initialize || !choose_config || !bind_api || !create_context ||
      !get_error || !impl->terminate || !impl->destroy_context || !impl->make_current) {
    return UnavailableError("libEGL.so.1 lacks EGL 1.5 entry points");
  }
  auto fail = [&](const char* step) {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%x", static_cast<unsigned>(get_error()));
    return UnavailableError(std::string("EGL off-screen context: ") + step + " failed (" + code +
                            ")");
  };
  EGLDisplay display = get_platform_display(kPlatformSurfacelessMesa, nullptr, nullptr);
  if (display == nullptr) return fail("surfaceless display (Mesa's EGL_MESA_platform_surfaceless)");
  EGLint major = 0, minor = 0;
  if (!initialize(display, &major, &minor)) return fail("eglInitialize");
  impl->display = display;
  const EGLint attributes[] = {
      kRedSize,        8,          kGreenSize,   8,           kBlueSize,    8,
      kAlphaSize,      8,          kDepthSize,   24,          kStencilSize, 8,
      kRenderableType, kOpenGlBit, kSurfaceType, kPbufferBit, kNone};
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (!choose_config(display, attributes, &config, 1, &count) || count < 1)
    return fail("choosing a desktop-GL config");
  if (!bind_api(kOpenGlApi)) return fail("eglBindAPI(OpenGL)");
  impl->context = create_context(display, config, nullptr, nullptr);
  if (impl->context == nullptr) return fail("eglCreateContext");
  if (!impl->make_current(display, nullptr, nullptr, impl->context))
    return fail("eglMakeCurrent (surfaceless)");
  return std::unique_ptr<EglContext>(new EglContext(std::move(impl)));
}

EglContext::EglContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EglContext::~EglContext() = default;

}  // namespace spirl::envs
