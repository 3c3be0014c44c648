#pragma once
// A headless OpenGL context for MuJoCo's renderer: EGL on Mesa's surfaceless platform
// (software llvmpipe; no display, no GPU needed). libEGL is loaded at run time (dlopen), so
// nothing links against GL and machines without it only lose rendering, with a clear
// error. Threading: a context is current on the thread that created it; create, use and
// destroy it on one thread.

#include <memory>

#include "common/status.h"

namespace spirl::envs {

// Owns one EGL display + desktop-GL context, current from Create() until destruction.
class EglContext {
 public:
  // kUnavailable naming the step that failed (no libEGL.so.1, no surfaceless platform, no
  // desktop-GL config, ...).
  static StatusOr<std::unique_ptr<EglContext>> Create();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

 private:
  struct Impl;
  explicit EglContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace spirl::envs
