#pragma once
// File ▸ New session…: the session's details before its folder is created, as QTM asks for a new
// project — folder, name, actor, date, marker layout, the emotions to record and an optional
// prompt list (copied in as prompts.tsv, what the recording panel and prep read). Everything is
// checked before anything is written (SessionInfo::Check, the prompt list through
// core::LoadPrompts, the folder through acq::CheckNewSessionFolder) and a refusal is shown in the
// dialog, which stays open. The fields are exposed and Validate() shows nothing, so tests fill and
// accept the dialog headless.
#include <filesystem>
#include <optional>

#include <QDialog>
#include <QString>

#include "core/emotion.h"
#include "core/session.h"

class QCheckBox;
class QComboBox;
class QDateEdit;
class QLabel;
class QLineEdit;

namespace facecap::viewer {

class EmotionChecks;
class StudioContext;

// What the dialog creates: the folder, its session.json and the prompt list to copy (empty: none,
// the recorder then uses data/prompts/sv_sentences.tsv).
struct NewSessionRequest {
  std::filesystem::path dir;
  core::SessionInfo info;
  std::filesystem::path prompt_file;
};

class NewSessionDialog : public QDialog {
  Q_OBJECT

 public:
  // `context` creates and opens the session on OK.
  explicit NewSessionDialog(StudioContext* context, QWidget* parent = nullptr);

  QLineEdit* folder_edit() const { return folder_; }
  QLineEdit* name_edit() const { return name_; }
  QLineEdit* actor_edit() const { return actor_; }
  QDateEdit* date_edit() const { return date_; }
  QComboBox* layout_box() const { return layout_; }  // built-in layout names (data/layouts/*.json)
  QCheckBox* emotion_box(core::Emotion emotion) const;
  QLineEdit* prompts_edit() const { return prompts_; }
  QLabel* error_label() const { return error_; }
  QString error_text() const;

  // The request the fields describe, after every check that needs no writing; on a refusal
  // nullopt, with the reason in error_text() (also shown in the dialog).
  std::optional<NewSessionRequest> Validate();

 public slots:
  // Validates, creates the session through the context and opens it; stays open with the reason
  // shown when anything is refused.
  void accept() override;

 private:
  void ChooseFolder();
  void ChoosePrompts();
  void FolderEdited(const QString& text);
  void ShowError(const QString& message);

  StudioContext* context_;
  QLineEdit* folder_ = nullptr;
  QLineEdit* name_ = nullptr;
  QLineEdit* actor_ = nullptr;
  QDateEdit* date_ = nullptr;
  QComboBox* layout_ = nullptr;
  EmotionChecks* emotions_ = nullptr;
  QLineEdit* prompts_ = nullptr;
  QLabel* error_ = nullptr;
  // The name follows the folder's while it is empty or still the last suggestion, so a name the
  // user typed (or a test set) is kept when the folder changes.
  QString suggested_name_;
};

}  // namespace facecap::viewer
