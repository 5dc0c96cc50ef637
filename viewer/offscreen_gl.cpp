#include "viewer/offscreen_gl.h"

#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QSurfaceFormat>

namespace facecap::viewer {

OffscreenGl::OffscreenGl(QScreen* screen) : screen_(screen) {}

OffscreenGl::~OffscreenGl() = default;

bool OffscreenGl::MakeCurrent() {
  if (failed_) return false;
  if (!context_) {
    surface_ = std::make_unique<QOffscreenSurface>(screen_);
    surface_->setFormat(QSurfaceFormat::defaultFormat());
    surface_->create();
    context_ = std::make_unique<QOpenGLContext>();
    context_->setFormat(QSurfaceFormat::defaultFormat());
    if (!surface_->isValid() || !context_->create()) {
      failed_ = true;
      return false;
    }
  }
  if (!context_->makeCurrent(surface_.get())) {
    failed_ = true;
    return false;
  }
  return true;
}

void OffscreenGl::DoneCurrent() {
  if (context_) context_->doneCurrent();
}

}  // namespace facecap::viewer
