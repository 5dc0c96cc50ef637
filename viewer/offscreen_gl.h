#pragma once
// An OpenGL context of the default surface format on an offscreen surface, owned by Qt: what
// VtkGlWidget renders VTK into. Its own file because Qt's context header includes gl.h, which
// must not meet vtk_glew.h in one translation unit.
#include <memory>

class QOffscreenSurface;
class QOpenGLContext;
class QScreen;

namespace facecap::viewer {

class OffscreenGl {
 public:
  explicit OffscreenGl(QScreen* screen);
  ~OffscreenGl();
  // Creates the context on first use; false when no context can be made current.
  bool MakeCurrent();
  void DoneCurrent();

 private:
  QScreen* screen_;
  std::unique_ptr<QOffscreenSurface> surface_;
  std::unique_ptr<QOpenGLContext> context_;
  bool failed_ = false;
};

}  // namespace facecap::viewer
