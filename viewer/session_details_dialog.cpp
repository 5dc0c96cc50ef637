#include "viewer/session_details_dialog.h"

#include <algorithm>
#include <map>
#include <string>

#include <QCheckBox>
#include <QDateEdit>
#include <QDialogButtonBox>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QVBoxLayout>

#include "viewer/session_form.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

namespace {

QLabel* FixedValue(const std::string& text, QWidget* parent) {
  auto* label = new QLabel(text.empty() ? QString("—") : QString::fromStdString(text), parent);
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  label->setToolTip("Fixed once the session exists: its takes were recorded and prepared with it");
  return label;
}

}  // namespace

SessionDetailsDialog::SessionDetailsDialog(StudioContext* context, QWidget* parent)
    : QDialog(parent), context_(context) {
  setWindowTitle("Session details");
  setObjectName("session_details_dialog");
  const SessionDocument* session = context_->session();
  const core::SessionInfo info = session ? session->context().info : core::SessionInfo{};
  std::map<std::string, int> takes_by_emotion;
  if (session)
    for (const auto& row : session->Takes()) ++takes_by_emotion[row.emotion];

  auto* form = new QFormLayout;
  form->addRow("Folder:", FixedValue(session ? session->dir().string() : std::string(), this));
  name_ = new QLineEdit(QString::fromStdString(info.name), this);
  name_->setObjectName("name");
  form->addRow("Session name:", name_);
  actor_ = new QLineEdit(QString::fromStdString(info.actor), this);
  actor_->setObjectName("actor");
  form->addRow("Actor:", actor_);
  date_ = MakeSessionDateEdit(info.date, this);
  form->addRow("Date:", date_);
  tracker_ = new QLineEdit(QString::fromStdString(info.tracker), this);
  tracker_->setObjectName("tracker");
  tracker_->setPlaceholderText("e.g. Qualisys QTM 2023.1");
  form->addRow("Tracker:", tracker_);

  emotions_ = new EmotionChecks(this);
  for (core::Emotion e : core::kAllEmotions) {
    const std::string name = core::ToString(e);
    const int takes = takes_by_emotion.count(name) ? takes_by_emotion[name] : 0;
    QCheckBox* box = emotions_->box(e);
    box->setChecked(std::find(info.emotions.begin(), info.emotions.end(), name) != info.emotions.end() || takes > 0);
    if (takes > 0) {
      box->setEnabled(false);
      box->setToolTip(QString("%1 take(s) recorded in %2: it stays").arg(takes).arg(QString::fromStdString(name)));
    }
  }
  form->addRow("Emotions:", emotions_);
  notes_ = new QPlainTextEdit(QString::fromStdString(info.notes), this);
  notes_->setObjectName("notes");
  notes_->setFixedHeight(80);
  form->addRow("Notes:", notes_);
  form->addRow("Marker layout:", FixedValue(info.marker_layout, this));
  form->addRow("Prompt list:", FixedValue(info.prompts.empty() ? "built-in Swedish sentences" : info.prompts, this));
  form->addRow("Marker rate:", FixedValue(QString::number(info.marker_rate_hz).toStdString() + " Hz", this));

  error_ = MakeErrorLabel(this);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Save | QDialogButtonBox::Cancel, this);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(error_);
  layout->addWidget(buttons);
  setMinimumWidth(560);
  connect(buttons, &QDialogButtonBox::accepted, this, &SessionDetailsDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &SessionDetailsDialog::reject);
}

QCheckBox* SessionDetailsDialog::emotion_box(core::Emotion emotion) const { return emotions_->box(emotion); }

QString SessionDetailsDialog::error_text() const { return error_->text(); }

acq::SessionDetails SessionDetailsDialog::details() const {
  acq::SessionDetails details;
  details.name = name_->text().trimmed().toStdString();
  details.actor = actor_->text().trimmed().toStdString();
  details.date = SessionDate(date_);
  details.tracker = tracker_->text().trimmed().toStdString();
  details.notes = notes_->toPlainText().toStdString();
  details.emotions = emotions_->Checked();
  return details;
}

void SessionDetailsDialog::accept() {
  QString error;
  if (context_->UpdateSessionDetails(details(), &error)) {
    error_->clear();
    QDialog::accept();
    return;
  }
  error_->setText(error.isEmpty() ? QString("No session is open.") : error);
}

}  // namespace facecap::viewer
