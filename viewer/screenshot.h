#pragma once
// A picture of a whole window including its OpenGL content. QWidget::grab() paints widgets into
// a pixmap; a QOpenGLWidget's own content there depends on the platform, so every VtkGlWidget is
// re-rendered and its framebuffer (grabFramebuffer) painted over its place in the picture.
#include <QImage>
#include <QString>

class QWidget;

namespace facecap::viewer {

QImage GrabWindow(QWidget* window);
// Grabs and writes a PNG; false after reporting the error.
bool SaveScreenshot(QWidget* window, const QString& path);

}  // namespace facecap::viewer
