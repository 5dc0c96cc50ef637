// The cleaning panel's relabel, unlabelled-track and trim edits (the panel's other edits are in
// cleaning_panel.cpp): their rows of the form, and the edits themselves.
#include "viewer/cleaning_panel.h"

#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSpinBox>
#include <QUndoStack>

#include "core/error.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

void CleaningPanel::AddMoreEditRows(QFormLayout* form) {
  relabel_to_ = new QComboBox(this);
  relabel_to_->setObjectName("relabel_to");
  auto* relabel = new QPushButton("Relabel as", this);
  relabel->setObjectName("relabel");
  relabel->setToolTip("move the selected marker's samples in the range to another label");
  auto* relabel_row = new QHBoxLayout;
  relabel_row->addWidget(relabel);
  relabel_row->addWidget(relabel_to_, 1);
  form->addRow("Relabel", relabel_row);

  unlabelled_ = new QComboBox(this);
  unlabelled_->setObjectName("unlabelled_tracks");
  assign_to_ = new QComboBox(this);
  assign_to_->setObjectName("assign_to");
  assign_ = new QPushButton("Assign to", this);
  assign_->setObjectName("assign_track");
  unlabelled_note_ = new QLabel(this);
  unlabelled_note_->setObjectName("unlabelled_note");
  unlabelled_note_->setWordWrap(true);
  auto* assign_row = new QHBoxLayout;
  assign_row->addWidget(unlabelled_, 1);
  assign_row->addWidget(assign_);
  assign_row->addWidget(assign_to_, 1);
  form->addRow("Unlabelled", assign_row);
  form->addRow("", unlabelled_note_);

  auto* trim = new QPushButton("Trim take to range", this);
  trim->setObjectName("trim_take");
  trim->setToolTip("keep only the frames of the range (markers, analog, events, take-time labels)");
  form->addRow("Take", trim);

  connect(relabel, &QPushButton::clicked, this, [this] { Relabel(relabel_to_->currentData().toInt()); });
  connect(assign_, &QPushButton::clicked, this,
          [this] { Assign(unlabelled_->currentData().toInt(), assign_to_->currentData().toInt()); });
  connect(trim, &QPushButton::clicked, this, &CleaningPanel::Trim);
  // The tracks listed are those in the range, so the list follows the range and the take's edits.
  connect(first_, &QSpinBox::valueChanged, this, &CleaningPanel::RefreshUnlabelled);
  connect(last_, &QSpinBox::valueChanged, this, &CleaningPanel::RefreshUnlabelled);
  RefreshUnlabelled();
}

void CleaningPanel::FillMarkerLists() {
  const TakeData* take = context_->take();
  for (QComboBox* box : {swap_with_, relabel_to_, assign_to_}) {
    const QString kept = box->currentText();
    box->clear();
    for (int m = 0; take && m < take->lab.marker_count(); ++m) box->addItem(QString::fromStdString(take->lab.marker_names[m]), m);
    if (const int index = box->findText(kept); index >= 0) box->setCurrentIndex(index);
  }
}

std::vector<std::pair<int, QString>> CleaningPanel::ListedTracks() const {
  std::vector<std::pair<int, QString>> tracks;
  for (int i = 0; i < unlabelled_->count(); ++i) tracks.emplace_back(unlabelled_->itemData(i).toInt(), unlabelled_->itemText(i));
  return tracks;
}

void CleaningPanel::RefreshUnlabelled() {
  if (!unlabelled_) return;
  const TakeData* take = context_->take();
  const int kept = unlabelled_->currentData().isValid() ? unlabelled_->currentData().toInt() : -1;
  unlabelled_->clear();
  const bool available = take && take->unlabelled.has_value();
  for (QWidget* widget : std::initializer_list<QWidget*>{unlabelled_, assign_, assign_to_}) widget->setEnabled(available);
  if (!available) {
    unlabelled_note_->setText(take ? QString::fromStdString(take->unlabelled_note) : QString("open a take first"));
    return;
  }
  const std::int64_t first = first_->value(), end = last_->value() + 1;
  for (const UnlabelledTrack& track : UnlabelledTracksIn(*take, first, end))
    unlabelled_->addItem(QString("%1  frames %2–%3 (%4 in range)")
                             .arg(QString::fromStdString(track.name)).arg(track.first).arg(track.last).arg(track.samples_in_range),
                         track.track);
  if (const int index = unlabelled_->findData(kept); index >= 0) unlabelled_->setCurrentIndex(index);
  unlabelled_note_->setText(unlabelled_->count() == 0
                                ? QString("no unlabelled track has samples in frames %1–%2").arg(first).arg(end - 1)
                                : QString("%1 of %2 unlabelled tracks have samples in frames %3–%4")
                                      .arg(unlabelled_->count()).arg(take->unlabelled->marker_count()).arg(first).arg(end - 1));
  assign_->setEnabled(unlabelled_->count() > 0);
}

void CleaningPanel::ShowResult(const QString& text) {
  last_result_ = text;
  result_->setText(text);
}

bool CleaningPanel::ConfirmOverwrite(Overwrite overwrite, std::int64_t samples, const QString& target) {
  if (samples == 0 || overwrite == Overwrite::kOverwrite) return true;
  if (overwrite == Overwrite::kAsk && !HeadlessErrors())
    return QMessageBox::question(this, "Overwrite samples?",
                                 QString("%1 already has %2 samples in the range that this edit would overwrite. Overwrite them?")
                                     .arg(target).arg(samples)) == QMessageBox::Yes;
  ShowResult(QString("not done: %1 already has %2 samples in the range (confirm overwriting them)").arg(target).arg(samples));
  return false;
}

bool CleaningPanel::Relabel(int target, Overwrite overwrite) {
  int marker;
  std::int64_t first, end;
  if (!CheckReady(&marker, &first, &end)) return false;
  try {
    const TakeData& take = *context_->take();
    if (target < 0 || target >= take.lab.marker_count()) throw Error("choose the marker to relabel as");
    const QString source_name = QString::fromStdString(take.lab.marker_names[marker]);
    const QString target_name = QString::fromStdString(take.lab.marker_names[target]);
    if (target == marker) throw Error(QString("%1 cannot be relabelled as itself: choose another marker").arg(source_name).toStdString());
    const std::int64_t both = CountOverlap(take.lab, marker, take.lab, target, first, end);
    if (!ConfirmOverwrite(overwrite, both, target_name)) return false;
    SampleBlock after = ComputeRelabel(take, marker, target, first, end, both > 0);
    SampleBlock before = ReadBlock(take.lab, {marker, target}, first, end - first);
    const QString text = QString("relabel %1 as %2 %3–%4").arg(source_name, target_name).arg(first).arg(end - 1);
    if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), std::move(after), text)))
      throw Error(context_->EditsBlocked().toStdString());
    ShowResult(both > 0 ? QString("%1 (%2 samples of %3 overwritten)").arg(text).arg(both).arg(target_name) : text);
    return true;
  } catch (...) {
    const QString error = DescribeCurrentException();
    ShowResult("relabel failed: " + error);
    ReportError(this, "Cannot relabel", error);
    return false;
  }
}

bool CleaningPanel::Assign(int track, int target, Overwrite overwrite) {
  const TakeData* take = context_->take();
  std::int64_t first = first_->value(), end = last_->value() + 1;
  try {
    if (!take) throw Error("open a take first");
    if (!take->unlabelled) throw Error(take->unlabelled_note);
    if (end <= first) throw Error("the range's last frame is before its first");
    if (target < 0 || target >= take->lab.marker_count()) throw Error("choose the marker to assign the track to");
    if (track < 0 || track >= take->unlabelled->marker_count()) throw Error("choose an unlabelled track (none has samples in the range?)");
    const QString track_name = QString::fromStdString(take->unlabelled->marker_names[track]);
    const QString target_name = QString::fromStdString(take->lab.marker_names[target]);
    const std::int64_t both = CountOverlap(*take->unlabelled, track, take->lab, target, first, end);
    if (!ConfirmOverwrite(overwrite, both, target_name)) return false;
    SampleBlock after = ComputeAssign(*take, track, target, first, end, both > 0);
    SampleBlock before = ReadBlock(take->lab, {target}, first, end - first);
    const QString text = QString("assign %1 to %2 %3–%4").arg(track_name, target_name).arg(first).arg(end - 1);
    if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), std::move(after), text)))
      throw Error(context_->EditsBlocked().toStdString());
    ShowResult(both > 0 ? QString("%1 (%2 samples of %3 overwritten)").arg(text).arg(both).arg(target_name) : text);
    return true;
  } catch (...) {
    const QString error = DescribeCurrentException();
    ShowResult("assign failed: " + error);
    ReportError(this, "Cannot assign the track", error);
    return false;
  }
}

bool CleaningPanel::Trim() {
  const TakeData* take = context_->take();
  const std::int64_t first = first_->value(), end = last_->value() + 1;
  try {
    if (!take) throw Error("open a take first");
    // The head-frame job writes its result into the open take by frame: let it finish first.
    if (context_->head_pending()) throw Error("the head frame is still being computed: trim when it is shown");
    CheckTrim(*take, first, end);
    const QString text = QString("trim to frames %1–%2 (%3 of %4)").arg(first).arg(end - 1).arg(end - first).arg(take->frames());
    if (!context_->PushEdit(new TrimCommand(context_, {first, end}, text))) throw Error(context_->EditsBlocked().toStdString());
    ShowResult(text);
    return true;
  } catch (...) {
    const QString error = DescribeCurrentException();
    ShowResult("trim refused: " + error);
    ReportError(this, "Cannot trim the take", error);
    return false;
  }
}

}  // namespace facecap::viewer
