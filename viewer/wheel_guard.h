#pragma once
// Only focused controls take the mouse wheel: a wheel over a combo box or spin box that does not
// have the keyboard focus scrolls the panel under it instead of changing the value (QComboBox and
// the spin boxes otherwise change on any wheel over them, and take the focus from it). The focus
// comes from a click or Tab as before.
#include <QObject>

namespace facecap::viewer {

class WheelGuard : public QObject {
  Q_OBJECT

 public:
  using QObject::QObject;

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;
};

// Installs a WheelGuard on the application, owned by `owner` (the studio window): every combo box
// and spin box of the application is guarded while `owner` lives, also those created later.
void InstallWheelGuard(QObject* owner);

}  // namespace facecap::viewer
