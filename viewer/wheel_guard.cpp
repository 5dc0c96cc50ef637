#include "viewer/wheel_guard.h"

#include <QAbstractSpinBox>
#include <QApplication>
#include <QComboBox>
#include <QEvent>

namespace facecap::viewer {
namespace {

QWidget* GuardedControl(QObject* watched) {
  if (auto* combo = qobject_cast<QComboBox*>(watched)) return combo;
  if (auto* spin = qobject_cast<QAbstractSpinBox*>(watched)) return spin;
  return nullptr;
}

}  // namespace

bool WheelGuard::eventFilter(QObject* watched, QEvent* event) {
  const QEvent::Type type = event->type();
  if (type != QEvent::Wheel && type != QEvent::Polish) return false;
  QWidget* control = GuardedControl(watched);
  if (!control) return false;
  if (type == QEvent::Polish) {
    // Qt::WheelFocus would hand the focus to the control under a wheel before it is filtered.
    if (control->focusPolicy() == Qt::WheelFocus) control->setFocusPolicy(Qt::StrongFocus);
    return false;
  }
  if (control->hasFocus()) return false;
  // Ignored and filtered: QApplication passes the wheel on to the parent (the scroll area).
  event->ignore();
  return true;
}

void InstallWheelGuard(QObject* owner) {
  // Controls polished before the guard was there (a window's own constructor) are set here.
  for (QWidget* widget : QApplication::allWidgets())
    if (QWidget* control = GuardedControl(widget); control && control->focusPolicy() == Qt::WheelFocus)
      control->setFocusPolicy(Qt::StrongFocus);
  // One per window: two windows' guards decide alike, and each goes with its window.
  QCoreApplication::instance()->installEventFilter(new WheelGuard(owner));
}

}  // namespace facecap::viewer
