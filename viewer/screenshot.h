#pragma once
// A picture of a whole window including its 3D views. QWidget::grab() paints every widget into a
// pixmap; a VtkGlWidget is a raster widget that renders VTK offscreen in its paint event, so its
// current frame is part of the picture.
#include <QImage>
#include <QString>

class QWidget;

namespace facecap::viewer {

QImage GrabWindow(QWidget* window);
// Grabs and writes a PNG; false after reporting the error.
bool SaveScreenshot(QWidget* window, const QString& path);

}  // namespace facecap::viewer
