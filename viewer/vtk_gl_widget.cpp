// vtk_glew.h must come before any Qt OpenGL header (it refuses to follow gl.h).
#include <vtk_glew.h>

#include "viewer/vtk_gl_widget.h"

#include <QKeyEvent>
#include <QMouseEvent>
#include <QPainter>
#include <QSurfaceFormat>
#include <QWheelEvent>

#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include "viewer/error_report.h"
#include "viewer/offscreen_gl.h"

namespace facecap::viewer {

void SetDefaultSurfaceFormat() {
  QSurfaceFormat format;
  format.setRenderableType(QSurfaceFormat::OpenGL);
  format.setVersion(3, 2);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  format.setStencilBufferSize(8);
  format.setRedBufferSize(8);
  format.setGreenBufferSize(8);
  format.setBlueBufferSize(8);
  format.setAlphaBufferSize(8);
  format.setSamples(0);  // VTK does its own antialiasing passes when asked
  QSurfaceFormat::setDefaultFormat(format);
}

VtkGlWidget::VtkGlWidget(QWidget* parent)
    : QWidget(parent),
      window_(vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New()),
      renderer_(vtkSmartPointer<vtkRenderer>::New()),
      interactor_(vtkSmartPointer<vtkGenericRenderWindowInteractor>::New()) {
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(true);
  setMinimumSize(200, 150);
  // Every pixel is painted from the frame: no background fill first.
  setAttribute(Qt::WA_OpaquePaintEvent);
  window_->AddRenderer(renderer_);
  window_->SetReadyForRendering(false);
  // VTK's default of 8× multisampling makes every frame ~20× slower on Mesa's software renderer
  // (xvfb, remote desktops).
  window_->SetMultiSamples(0);
  // The frame is read back from VTK's display framebuffer; VTK must not blit to framebuffer 0.
  window_->SetFrameBlitModeToNoBlit();
  interactor_->SetRenderWindow(window_);
  // The style calls Render() on the interactor after each camera change; rendering happens only
  // in RenderFrame (where the context is current), so the interactor must not render itself: every
  // forwarded event schedules update() instead.
  interactor_->EnableRenderOff();
  auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
  interactor_->SetInteractorStyle(style);
  interactor_->Initialize();
}

VtkGlWidget::~VtkGlWidget() {
  // VTK releases its GL resources in Finalize; the context must be current for that.
  if (gl_ready_ && gl_->MakeCurrent()) {
    window_->Finalize();
    gl_->DoneCurrent();
  }
}

vtkRenderer* VtkGlWidget::renderer() const { return renderer_; }
vtkGenericOpenGLRenderWindow* VtkGlWidget::render_window() const { return window_; }

bool VtkGlWidget::MakeCurrent() {
  if (!gl_) gl_ = std::make_unique<OffscreenGl>(screen());
  if (!gl_->MakeCurrent()) {
    if (!gl_failure_reported_)
      ReportError(this, "Cannot show the 3D view", "no OpenGL 3.2 context could be created on this display");
    gl_failure_reported_ = true;
    return false;
  }
  if (!gl_ready_) {
    window_->SetOwnContext(false);
    window_->SetIsCurrent(true);
    window_->OpenGLInitContext();
    gl_ready_ = true;
  }
  return true;
}

void VtkGlWidget::RenderFrame() {
  if (!MakeCurrent()) return;
  const double ratio = devicePixelRatioF();
  const int pw = std::max(1, static_cast<int>(width() * ratio + 0.5));
  const int ph = std::max(1, static_cast<int>(height() * ratio + 0.5));
  window_->SetIsCurrent(true);
  vtkOpenGLState* state = window_->GetState();
  state->Reset();
  state->Push();
  // VTK expects GL_LEQUAL (coincident geometry such as edges on surfaces).
  state->vtkglDepthFunc(GL_LEQUAL);
  window_->SetReadyForRendering(true);
  window_->SetSize(pw, ph);
  interactor_->SetSize(pw, ph);
  window_->Render();
  // The finished frame is in VTK's display ("front") framebuffer, bottom row first.
  if (!pixels_) pixels_ = vtkSmartPointer<vtkUnsignedCharArray>::New();
  window_->GetRGBACharPixelData(0, 0, pw - 1, ph - 1, 1, pixels_, 0);
  state->Pop();
  window_->SetReadyForRendering(false);
  const QImage bottom_up(pixels_->GetPointer(0), pw, ph, pw * 4, QImage::Format_RGBX8888);
  frame_ = bottom_up.mirrored(false, true);
  frame_.setDevicePixelRatio(ratio);
  rendered_ = true;
  emit Rendered();
}

QImage VtkGlWidget::grabFramebuffer() {
  RenderFrame();
  return frame_;
}

void VtkGlWidget::paintEvent(QPaintEvent*) {
  RenderFrame();
  QPainter painter(this);
  if (frame_.isNull()) {
    painter.fillRect(rect(), Qt::black);
    return;
  }
  painter.drawImage(QRectF(0, 0, width(), height()), frame_);
}

void VtkGlWidget::resizeEvent(QResizeEvent* event) {
  const double ratio = devicePixelRatioF();
  const int pw = static_cast<int>(width() * ratio + 0.5), ph = static_cast<int>(height() * ratio + 0.5);
  window_->SetSize(pw, ph);
  interactor_->SetSize(pw, ph);
  interactor_->InvokeEvent(vtkCommand::ConfigureEvent, nullptr);
  QWidget::resizeEvent(event);
}

bool VtkGlWidget::WorldToWidget(const double world[3], QPointF* widget) const {
  if (!rendered_) return false;
  renderer_->SetWorldPoint(world[0], world[1], world[2], 1.0);
  renderer_->WorldToDisplay();
  double display[3];
  renderer_->GetDisplayPoint(display);
  const double ratio = devicePixelRatioF();
  const int* size = window_->GetSize();
  *widget = QPointF(display[0] / ratio, (size[1] - display[1]) / ratio);
  return true;
}

void VtkGlWidget::SetEventPosition(const QPointF& position, Qt::KeyboardModifiers modifiers, bool repeat) {
  const double ratio = devicePixelRatioF();
  interactor_->SetEventInformationFlipY(static_cast<int>(position.x() * ratio + 0.5),
                                        static_cast<int>(position.y() * ratio + 0.5),
                                        (modifiers & Qt::ControlModifier) ? 1 : 0,
                                        (modifiers & Qt::ShiftModifier) ? 1 : 0, 0, repeat ? 1 : 0);
  interactor_->SetAltKey((modifiers & Qt::AltModifier) ? 1 : 0);
}

void VtkGlWidget::mousePressEvent(QMouseEvent* event) {
  SetEventPosition(event->position(), event->modifiers(), false);
  switch (event->button()) {
    case Qt::LeftButton:
      left_down_ = true;
      press_position_ = event->position().toPoint();
      interactor_->InvokeEvent(vtkCommand::LeftButtonPressEvent, nullptr);
      break;
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonPressEvent, nullptr); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonPressEvent, nullptr); break;
    default: break;
  }
  setFocus();
  update();
}

void VtkGlWidget::mouseReleaseEvent(QMouseEvent* event) {
  SetEventPosition(event->position(), event->modifiers());
  switch (event->button()) {
    case Qt::LeftButton: {
      interactor_->InvokeEvent(vtkCommand::LeftButtonReleaseEvent, nullptr);
      const QPoint moved = event->position().toPoint() - press_position_;
      if (left_down_ && moved.manhattanLength() <= 4) emit Clicked(event->position());
      left_down_ = false;
      break;
    }
    case Qt::MiddleButton: interactor_->InvokeEvent(vtkCommand::MiddleButtonReleaseEvent, nullptr); break;
    case Qt::RightButton: interactor_->InvokeEvent(vtkCommand::RightButtonReleaseEvent, nullptr); break;
    default: break;
  }
  update();
}

void VtkGlWidget::mouseMoveEvent(QMouseEvent* event) {
  SetEventPosition(event->position(), event->modifiers());
  interactor_->InvokeEvent(vtkCommand::MouseMoveEvent, nullptr);
  if (event->buttons() != Qt::NoButton) update();
}

void VtkGlWidget::wheelEvent(QWheelEvent* event) {
  SetEventPosition(event->position(), event->modifiers());
  const int delta = event->angleDelta().y();
  if (delta > 0) interactor_->InvokeEvent(vtkCommand::MouseWheelForwardEvent, nullptr);
  if (delta < 0) interactor_->InvokeEvent(vtkCommand::MouseWheelBackwardEvent, nullptr);
  event->accept();
  update();
}

void VtkGlWidget::keyPressEvent(QKeyEvent* event) {
  const QString text = event->text();
  const char key = text.isEmpty() ? '\0' : text.at(0).toLatin1();
  // VTK's style quits the application on 'q'/'e' and toggles stereo on '3': keep those in Qt.
  if (key == 'q' || key == 'e' || key == '3' || key == '\0') {
    QWidget::keyPressEvent(event);
    return;
  }
  const QPointF cursor = mapFromGlobal(QCursor::pos());
  SetEventPosition(cursor, event->modifiers(), event->isAutoRepeat());
  interactor_->SetKeyCode(key);
  interactor_->SetKeySym(text.toLatin1().constData());
  interactor_->InvokeEvent(vtkCommand::KeyPressEvent, nullptr);
  interactor_->InvokeEvent(vtkCommand::CharEvent, nullptr);
  update();
}

void VtkGlWidget::keyReleaseEvent(QKeyEvent* event) {
  const QString text = event->text();
  if (text.isEmpty()) {
    QWidget::keyReleaseEvent(event);
    return;
  }
  interactor_->SetKeyCode(text.at(0).toLatin1());
  interactor_->InvokeEvent(vtkCommand::KeyReleaseEvent, nullptr);
}

void VtkGlWidget::enterEvent(QEnterEvent* event) {
  interactor_->InvokeEvent(vtkCommand::EnterEvent, nullptr);
  QWidget::enterEvent(event);
}

void VtkGlWidget::leaveEvent(QEvent* event) {
  interactor_->InvokeEvent(vtkCommand::LeaveEvent, nullptr);
  QWidget::leaveEvent(event);
}

}  // namespace facecap::viewer
