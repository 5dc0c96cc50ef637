#include "viewer/new_session_dialog.h"

#include <algorithm>
#include <string>
#include <vector>

#include <QCheckBox>
#include <QComboBox>
#include <QDateEdit>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QVBoxLayout>

#include "acquisition/catalog/session_folder.h"
#include "core/data_dir.h"
#include "core/marker_layout.h"
#include "core/speech/prompts.h"
#include "viewer/error_report.h"
#include "viewer/session_form.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

// The built-in layouts: data/layouts/<name>.json, listed by name, which is what session.json's
// marker_layout holds and prep resolves through DataFile("layouts/<name>.json").
std::vector<QString> ShippedLayouts() {
  std::vector<QString> names;
  try {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(core::DataDir() / "layouts", ec))
      if (entry.path().extension() == ".json") names.push_back(QString::fromStdString(entry.path().stem().string()));
  } catch (...) {
    // No data folder: the box stays empty and Validate() says why.
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The session name a folder suggests (its last component; "a/b/" gives "b").
QString FolderName(const QString& folder) {
  if (folder.trimmed().isEmpty()) return {};
  const fs::path path = fs::path(folder.trimmed().toStdString()).lexically_normal();
  std::string name = path.filename().string();
  if (name.empty()) name = path.parent_path().filename().string();
  return QString::fromStdString(name);
}

// A path field with its "Browse…" button (named `button_name`) beside it; the button is returned.
QPushButton* AddPathRow(QFormLayout* form, const QString& label, QLineEdit* edit, const QString& button_name) {
  auto* button = new QPushButton("Browse…", edit->parentWidget());
  button->setObjectName(button_name);
  auto* row = new QHBoxLayout;
  row->addWidget(edit, 1);
  row->addWidget(button);
  form->addRow(label, row);
  return button;
}

}  // namespace

NewSessionDialog::NewSessionDialog(StudioContext* context, QWidget* parent) : QDialog(parent), context_(context) {
  setWindowTitle("New session");
  setObjectName("new_session_dialog");
  auto* form = new QFormLayout;

  folder_ = new QLineEdit(this);
  folder_->setObjectName("folder");
  folder_->setPlaceholderText("a new or empty folder");
  QPushButton* browse_folder = AddPathRow(form, "Folder:", folder_, "browse_folder");

  name_ = new QLineEdit(this);
  name_->setObjectName("name");
  form->addRow("Session name:", name_);
  actor_ = new QLineEdit(this);
  actor_->setObjectName("actor");
  actor_->setPlaceholderText("actor id or name");
  form->addRow("Actor:", actor_);

  date_ = MakeSessionDateEdit({}, this);  // today
  form->addRow("Date:", date_);

  layout_ = new QComboBox(this);
  layout_->setObjectName("layout");
  for (const QString& name : ShippedLayouts()) layout_->addItem(name);
  // paper29 is what DefaultSessionInfo and prep's fallback use.
  if (const int paper29 = layout_->findText("paper29"); paper29 >= 0) layout_->setCurrentIndex(paper29);
  form->addRow("Marker layout:", layout_);

  emotions_ = new EmotionChecks(this);
  form->addRow("Emotions:", emotions_);

  prompts_ = new QLineEdit(this);
  prompts_->setObjectName("prompts");
  prompts_->setPlaceholderText("none: the built-in Swedish sentences");
  QPushButton* browse_prompts = AddPathRow(form, "Prompt list:", prompts_, "browse_prompts");

  error_ = MakeErrorLabel(this);

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
  buttons->button(QDialogButtonBox::Ok)->setText("Create");
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(error_);
  layout->addWidget(buttons);
  setMinimumWidth(560);

  connect(browse_folder, &QPushButton::clicked, this, &NewSessionDialog::ChooseFolder);
  connect(browse_prompts, &QPushButton::clicked, this, &NewSessionDialog::ChoosePrompts);
  connect(folder_, &QLineEdit::textChanged, this, &NewSessionDialog::FolderEdited);
  connect(buttons, &QDialogButtonBox::accepted, this, &NewSessionDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &NewSessionDialog::reject);
}

QCheckBox* NewSessionDialog::emotion_box(core::Emotion emotion) const { return emotions_->box(emotion); }

QString NewSessionDialog::error_text() const { return error_->text(); }

void NewSessionDialog::ShowError(const QString& message) { error_->setText(message); }

void NewSessionDialog::FolderEdited(const QString& text) {
  const QString suggestion = FolderName(text);
  if (name_->text().isEmpty() || name_->text() == suggested_name_) name_->setText(suggestion);
  suggested_name_ = suggestion;
}

void NewSessionDialog::ChooseFolder() {
  // A save dialog, so a folder that does not exist yet can be named (the session creates it).
  const QString dir = QFileDialog::getSaveFileName(this, "New session folder (a new or empty folder)", folder_->text(),
                                                   {}, nullptr,
                                                   QFileDialog::ShowDirsOnly | QFileDialog::DontConfirmOverwrite);
  if (!dir.isEmpty()) folder_->setText(dir);
}

void NewSessionDialog::ChoosePrompts() {
  const QString file = QFileDialog::getOpenFileName(this, "Prompt list (id<TAB>sentence per line)", prompts_->text(),
                                                    "Prompt lists (*.tsv *.txt);;All files (*)");
  if (!file.isEmpty()) prompts_->setText(file);
}

std::optional<NewSessionRequest> NewSessionDialog::Validate() {
  NewSessionRequest request;
  const QString folder = folder_->text().trimmed();
  core::SessionInfo& info = request.info;
  info.name = name_->text().trimmed().toStdString();
  info.actor = actor_->text().trimmed().toStdString();
  info.date = SessionDate(date_);
  info.marker_layout = layout_->currentText().toStdString();
  info.emotions = emotions_->Checked();
  const QString prompts = prompts_->text().trimmed();

  // The first refusal is shown; the order is the form's, top to bottom.
  QString refusal;
  if (folder.isEmpty()) {
    refusal = "Choose a folder for the session (a new or empty folder).";
  } else if (info.name.empty()) {
    refusal = "The session needs a name.";
  } else if (info.emotions.empty()) {
    refusal = "Choose at least one emotion to record.";
  } else if (info.marker_layout.empty()) {
    refusal = "No marker layout to choose: data/layouts/ has none (set FACECAP_DATA_DIR).";
  }
  if (!refusal.isEmpty()) {
    ShowError(refusal);
    return std::nullopt;
  }
  request.dir = fs::absolute(folder.toStdString()).lexically_normal();
  QString context = folder;
  try {
    context = "marker layout " + layout_->currentText();
    core::MarkerLayout::Load(core::DataFile("layouts/" + info.marker_layout + ".json"));
    if (!prompts.isEmpty()) {
      context = prompts;
      request.prompt_file = fs::absolute(prompts.toStdString());
      // LoadPrompts' errors name the file and line, which is what the user needs to fix it.
      if (core::LoadPrompts(request.prompt_file).empty()) {
        ShowError(QString("The prompt list %1 has no prompts (one id<TAB>sentence per line).").arg(prompts));
        return std::nullopt;
      }
      info.prompts = acq::kSessionPromptsFileName;
    }
    context = "session";
    info.Check();
    context = folder;
    acq::CheckNewSessionFolder(request.dir);
  } catch (...) {
    ShowError(DescribeCurrentException(context));
    return std::nullopt;
  }
  ShowError({});
  return request;
}

void NewSessionDialog::accept() {
  const std::optional<NewSessionRequest> request = Validate();
  if (!request) return;
  QString error;
  if (context_->CreateSession(request->dir, request->info, request->prompt_file, &error)) {
    QDialog::accept();
    return;
  }
  // Created but not opened (OpenSession reported why): the folder is a session now, so the form
  // has nothing left to do.
  if (error.isEmpty() && fs::exists(request->dir / "session.json")) {
    QDialog::reject();
    return;
  }
  ShowError(error);
}

}  // namespace facecap::viewer
