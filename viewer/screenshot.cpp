#include "viewer/screenshot.h"

#include <QWidget>

#include "viewer/error_report.h"

namespace facecap::viewer {

QImage GrabWindow(QWidget* window) { return window->grab().toImage().convertToFormat(QImage::Format_RGB32); }

bool SaveScreenshot(QWidget* window, const QString& path) {
  const QImage image = GrabWindow(window);
  if (image.isNull() || !image.save(path, "PNG")) {
    ReportError(window, "Cannot save the screenshot", QString("could not write %1").arg(path));
    return false;
  }
  return true;
}

}  // namespace facecap::viewer
