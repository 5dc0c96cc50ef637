#include "viewer/screenshot.h"

#include <QPainter>
#include <QWidget>

#include "viewer/error_report.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::viewer {

QImage GrabWindow(QWidget* window) {
  QImage image = window->grab().toImage().convertToFormat(QImage::Format_RGB32);
  QPainter painter(&image);
  const double ratio = image.devicePixelRatio();
  for (VtkGlWidget* gl : window->findChildren<VtkGlWidget*>()) {
    if (!gl->isVisible()) continue;
    const QImage content = gl->grabFramebuffer();  // renders (paintGL) and reads back
    const QPoint origin = gl->mapTo(window, QPoint(0, 0));
    painter.drawImage(QRectF(origin.x(), origin.y(), gl->width(), gl->height()), content);
  }
  (void)ratio;
  return image;
}

bool SaveScreenshot(QWidget* window, const QString& path) {
  const QImage image = GrabWindow(window);
  if (image.isNull() || !image.save(path, "PNG")) {
    ReportError(window, "Cannot save the screenshot", QString("could not write %1").arg(path));
    return false;
  }
  return true;
}

}  // namespace facecap::viewer
