#pragma once
// VTK rendering inside a Qt6 QOpenGLWidget. Debian's VTK 9.1 has Qt widgets for Qt5 only, so the
// studio hosts a vtkGenericOpenGLRenderWindow itself, as ARCHITECTURE.md ("known quirks")
// describes: Qt owns the context, VTK renders into its own framebuffer inside paintGL and the
// result is blitted into the widget's framebuffer; mouse and key events are forwarded to a
// vtkRenderWindowInteractor with a trackball camera (left: orbit, middle or shift+left: pan,
// right or wheel: zoom). A left click that does not move is reported as Clicked (picking).
//
// Call SetDefaultSurfaceFormat() before constructing the QApplication.
#include <QOpenGLWidget>
#include <QPoint>
#include <QPointF>

#include <vtkSmartPointer.h>

class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;

namespace facecap::viewer {

// OpenGL 3.2 core with a depth buffer, as VTK's OpenGL2 backend needs; set before QApplication.
void SetDefaultSurfaceFormat();

class VtkGlWidget : public QOpenGLWidget {
  Q_OBJECT

 public:
  explicit VtkGlWidget(QWidget* parent = nullptr);
  ~VtkGlWidget() override;

  vtkRenderer* renderer() const;
  vtkGenericOpenGLRenderWindow* render_window() const;

  // Where a world point (the scene's coordinates, mm) appears in widget coordinates (logical
  // pixels, origin top left), from the camera as last rendered. nullopt before the first render.
  bool WorldToWidget(const double world[3], QPointF* widget) const;
  // True once paintGL has rendered at least once (VTK's GL state is initialised).
  bool rendered() const { return rendered_; }

 signals:
  void Clicked(const QPointF& position);  // left press and release within 4 px
  void Rendered();

 protected:
  void initializeGL() override;
  void paintGL() override;
  void resizeGL(int w, int h) override;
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

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
  QPoint press_position_;
  bool left_down_ = false;
  bool rendered_ = false;
};

}  // namespace facecap::viewer
