#pragma once
// File ▸ Session details…: the open session's description — name, actor, date, tracker, notes and
// the emotions to record — edited in place and written to its session.json through
// StudioContext::UpdateSessionDetails (acq::UpdateSessionDetails). What the takes were recorded
// and prepared with (folder, marker layout, prompt list, rates) is shown but not editable; an
// emotion the catalog has takes in cannot be dropped (its box is disabled, and the library refuses
// it too). A refusal is shown in the dialog, which stays open.
#include <QDialog>
#include <QString>

#include "acquisition/catalog/session_folder.h"
#include "core/emotion.h"

class QCheckBox;
class QDateEdit;
class QLabel;
class QLineEdit;
class QPlainTextEdit;

namespace facecap::viewer {

class EmotionChecks;
class StudioContext;

class SessionDetailsDialog : public QDialog {
  Q_OBJECT

 public:
  // Filled from the context's open session; `context` must have one.
  explicit SessionDetailsDialog(StudioContext* context, QWidget* parent = nullptr);

  QLineEdit* name_edit() const { return name_; }
  QLineEdit* actor_edit() const { return actor_; }
  QDateEdit* date_edit() const { return date_; }
  QLineEdit* tracker_edit() const { return tracker_; }
  QPlainTextEdit* notes_edit() const { return notes_; }
  QCheckBox* emotion_box(core::Emotion emotion) const;
  QString error_text() const;
  acq::SessionDetails details() const;  // what the fields say

 public slots:
  // Writes the details; stays open with the reason shown when they are refused.
  void accept() override;

 private:
  StudioContext* context_;
  QLineEdit* name_ = nullptr;
  QLineEdit* actor_ = nullptr;
  QDateEdit* date_ = nullptr;
  QLineEdit* tracker_ = nullptr;
  QPlainTextEdit* notes_ = nullptr;
  EmotionChecks* emotions_ = nullptr;
  QLabel* error_ = nullptr;
};

}  // namespace facecap::viewer
