#pragma once
// VTK rendering inside a Qt6 widget. Debian's VTK 9.1 has Qt widgets for Qt5 only, so the studio
// hosts a vtkGenericOpenGLRenderWindow itself, as ARCHITECTURE.md ("known quirks") describes: Qt
// owns the OpenGL context, VTK renders into its own framebuffer with its GL state pushed and
// popped around the render. Mouse and key events are forwarded to a vtkRenderWindowInteractor
// with a trackball camera (left: orbit, middle or shift+left: pan, right or wheel: zoom). A left
// click that does not move is reported as Clicked (picking).
//
// Unlike ARCHITECTURE.md's QOpenGLWidget, the context is an offscreen one (QOffscreenSurface) and
// the widget is a plain raster widget that paints the frame read back from VTK's framebuffer.
// Why: a QOpenGLWidget turns its whole top-level window into an OpenGL-composed one, so every
// repaint of any label or chart in the studio re-composed the full 1280×800 window in GL — on
// Mesa's software renderer (xvfb, remote desktops, VMs) 11–14 ms per window update on top of the
// 3D render, the biggest share of the UI thread's time while recording or training
// (bench_studio_stalls; ~1 ms per update without it). The read-back is a synchronous copy of the
// frame (2.4 MB at 960×640), inside the frame times bench_viewer reports.
//
// Call SetDefaultSurfaceFormat() before constructing the QApplication.
#include <memory>

#include <QImage>
#include <QPoint>
#include <QPointF>
#include <QWidget>

#include <vtkSmartPointer.h>

class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkUnsignedCharArray;

namespace facecap::viewer {

class OffscreenGl;

// OpenGL 3.2 core with a depth buffer, as VTK's OpenGL2 backend needs; set before QApplication.
void SetDefaultSurfaceFormat();

class VtkGlWidget : public QWidget {
  Q_OBJECT

 public:
  explicit VtkGlWidget(QWidget* parent = nullptr);
  ~VtkGlWidget() override;

  vtkRenderer* renderer() const;
  vtkGenericOpenGLRenderWindow* render_window() const;

  // Where a world point (the scene's coordinates, mm) appears in widget coordinates (logical
  // pixels, origin top left), from the camera as last rendered. nullopt before the first render.
  bool WorldToWidget(const double world[3], QPointF* widget) const;
  // True once the view has rendered at least once (VTK's GL state is initialised).
  bool rendered() const { return rendered_; }
  // Renders now and returns the frame (device pixels, devicePixelRatio set); a null image when
  // no OpenGL context could be made (reported once through ReportError; the view stays black).
  QImage grabFramebuffer();

 signals:
  void Clicked(const QPointF& position);  // left press and release within 4 px
  void Rendered();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void keyReleaseEvent(QKeyEvent* event) override;
  void enterEvent(QEnterEvent* event) override;
  void leaveEvent(QEvent* event) override;

 private:
  void SetEventPosition(const QPointF& position, Qt::KeyboardModifiers modifiers, bool repeat = false);
  // Makes the offscreen context current, creating it (and VTK's GL state) the first time.
  bool MakeCurrent();
  // VTK renders the scene at the widget's size and the frame is read back into frame_.
  void RenderFrame();

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
  std::unique_ptr<OffscreenGl> gl_;
  bool gl_ready_ = false;  // VTK's GL state initialised in gl_
  bool gl_failure_reported_ = false;
  vtkSmartPointer<vtkUnsignedCharArray> pixels_;
  QImage frame_;
  QPoint press_position_;
  bool left_down_ = false;
  bool rendered_ = false;
};

}  // namespace facecap::viewer
