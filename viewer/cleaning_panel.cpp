#include "viewer/cleaning_panel.h"

#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <QUndoStack>
#include <QUndoView>
#include <QVBoxLayout>

#include "core/error.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"
#include "viewer/take_save.h"
#include "viewer/timeline_tracks.h"
#include "viewer/unsaved_edits.h"
#include "viewer/unsaved_prompt.h"

namespace facecap::viewer {

using Method = prep::GapFillOptions::Method;

CleaningPanel::CleaningPanel(StudioContext* context, TimelineTracks* tracks, QWidget* parent)
    : QWidget(parent), context_(context), tracks_(tracks) {
  setObjectName("cleaning_panel");
  marker_ = new QLabel("no marker selected: pick one in the 3D view", this);
  marker_->setObjectName("cleaning_marker");
  first_ = new QSpinBox(this);
  last_ = new QSpinBox(this);
  first_->setObjectName("range_first");
  last_->setObjectName("range_last");
  auto* gap = new QPushButton("Gap at cursor", this);
  auto* from = new QPushButton("From cursor", this);
  auto* to = new QPushButton("To cursor", this);
  method_ = new QComboBox(this);
  method_->setObjectName("fill_method");
  method_->addItem("auto (prep's choice)", int(Method::kAuto));
  method_->addItem("PCHIP (marker's own neighbours)", int(Method::kPchip));
  method_->addItem("correlation (other markers, PCA)", int(Method::kCorrelation));
  auto* preview = new QPushButton("Preview fill", this);
  auto* fill = new QPushButton("Fill", this);
  auto* remove = new QPushButton("Delete range", this);
  swap_with_ = new QComboBox(this);
  swap_with_->setObjectName("swap_with");
  auto* swap = new QPushButton("Swap with", this);
  auto* undo = new QPushButton("Undo", this);
  auto* redo = new QPushButton("Redo", this);
  auto* save = new QPushButton("Save take", this);
  save->setObjectName("save_take");
  auto* revert = new QPushButton("Revert to recorded…", this);
  revert->setObjectName("revert_take");
  revert->setToolTip("bring the take back to what was recorded (markers, trims, flags, its label edits); the current files are kept aside");
  result_ = new QLabel(this);
  result_->setObjectName("cleaning_result");
  result_->setWordWrap(true);
  history_ = new QUndoView(context_->undo_stack(), this);
  history_->setEmptyLabel("(take as opened)");

  auto* form = new QFormLayout;
  form->addRow("Marker", marker_);
  auto* range = new QHBoxLayout;
  range->addWidget(first_);
  range->addWidget(new QLabel("to", this));
  range->addWidget(last_);
  range->addWidget(gap);
  range->addWidget(from);
  range->addWidget(to);
  form->addRow("Frames", range);
  auto* fill_row = new QHBoxLayout;
  fill_row->addWidget(method_, 1);
  fill_row->addWidget(preview);
  fill_row->addWidget(fill);
  form->addRow("Fill", fill_row);
  auto* other = new QHBoxLayout;
  other->addWidget(remove);
  other->addWidget(swap);
  other->addWidget(swap_with_, 1);
  form->addRow("Edit", other);
  AddMoreEditRows(form);
  auto* undo_row = new QHBoxLayout;
  undo_row->addWidget(undo);
  undo_row->addWidget(redo);
  undo_row->addStretch();
  undo_row->addWidget(revert);
  undo_row->addWidget(save);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(result_);
  layout->addLayout(undo_row);
  layout->addWidget(history_, 1);

  connect(gap, &QPushButton::clicked, this, [this] {
    if (!SelectGapAtCursor()) result_->setText("the selected marker has no gap at or after the cursor");
  });
  connect(from, &QPushButton::clicked, this, [this] { first_->setValue(static_cast<int>(context_->frame())); });
  connect(to, &QPushButton::clicked, this, [this] { last_->setValue(static_cast<int>(context_->frame())); });
  connect(preview, &QPushButton::clicked, this, &CleaningPanel::Preview);
  connect(fill, &QPushButton::clicked, this, &CleaningPanel::Fill);
  connect(remove, &QPushButton::clicked, this, &CleaningPanel::Delete);
  connect(swap, &QPushButton::clicked, this, [this] { Swap(swap_with_->currentData().toInt()); });
  connect(undo, &QPushButton::clicked, context_, &StudioContext::Undo);
  connect(redo, &QPushButton::clicked, context_, &StudioContext::Redo);
  connect(save, &QPushButton::clicked, this, &CleaningPanel::Save);
  connect(revert, &QPushButton::clicked, this, [this] { RevertOpenTake(this, context_); });
  // Save is offered while there is something to save; the history list (whose clicks move the
  // stack directly) waits while a save writes the files.
  save->setEnabled(false);
  connect(context_->unsaved(), &UnsavedEdits::ModifiedChanged, save, [this, save](bool modified) {
    save->setEnabled(modified && context_->take() && !context_->take()->synthetic);
  });
  connect(context_, &StudioContext::SavingChanged, history_, [this](bool saving) { history_->setEnabled(!saving); });
  connect(context_, &StudioContext::TakeSaved, this, &CleaningPanel::ShowResult);
  connect(context_, &StudioContext::MarkerSelected, this, &CleaningPanel::OnSelectionChanged);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    const TakeData* take = context_->take();
    const int last = static_cast<int>(std::max<std::int64_t>(take->frames() - 1, 0));
    first_->setRange(0, last);
    last_->setRange(0, last);
    FillMarkerLists();
    RefreshUnlabelled();
    OnSelectionChanged();
  });
  // A preview belongs to one state of the take; any edit or undo makes it stale.
  connect(context_->undo_stack(), &QUndoStack::indexChanged, this, [this](int index) {
    tracks_->SetPreview(-1, 0, {});
    ShowStackMove(index);
  });
}

void CleaningPanel::ShowStackMove(int index) {
  const QUndoStack* stack = context_->undo_stack();
  auto texts = [stack](int from, int to) {
    QStringList list;
    for (int i = from; i < to; ++i) list << stack->text(i);
    return list.join("; ");
  };
  if (stack->count() == 0) {
    ShowResult(QString());
  } else if (index < stack_index_) {
    ShowResult("undone: " + texts(index, stack_index_));
  } else if (index > stack_index_ && next_command_ && stack->command(stack_index_) == next_command_) {
    ShowResult("redone: " + texts(stack_index_, index));
  }
  stack_index_ = index;
  next_command_ = index < stack->count() ? stack->command(index) : nullptr;
}

bool CleaningPanel::dirty() const { return !context_->undo_stack()->isClean(); }

void CleaningPanel::OnSelectionChanged() {
  const TakeData* take = context_->take();
  const int m = context_->selected_marker();
  marker_->setText(take && m >= 0 ? QString::fromStdString(take->lab.marker_names[m]) : "no marker selected: pick one in the 3D view");
  tracks_->SetPreview(-1, 0, {});
}

void CleaningPanel::SetRange(std::int64_t first, std::int64_t end) {
  first_->setValue(static_cast<int>(first));
  last_->setValue(static_cast<int>(end - 1));
}

void CleaningPanel::SetMethod(Method method) { method_->setCurrentIndex(std::max(0, method_->findData(int(method)))); }

bool CleaningPanel::SelectGapAtCursor() {
  const TakeData* take = context_->take();
  const int m = context_->selected_marker();
  if (!take || m < 0) return false;
  for (const SampleRun& run : MissingRuns(take->lab, m))
    if (run.end() > context_->frame()) {
      SetRange(run.first, run.end());
      return true;
    }
  return false;
}

bool CleaningPanel::CheckReady(int* marker, std::int64_t* first, std::int64_t* end) {
  const TakeData* take = context_->take();
  *marker = context_->selected_marker();
  *first = first_->value();
  *end = last_->value() + 1;
  QString problem;
  if (!take) problem = "open a take first";
  else if (*marker < 0) problem = "select a marker (click it in the 3D view)";
  else if (*end <= *first) problem = "the range's last frame is before its first";
  if (problem.isEmpty()) return true;
  result_->setText(problem);
  return false;
}

BackgroundJob* CleaningPanel::Preview() { return StartFill(false); }
BackgroundJob* CleaningPanel::Fill() { return StartFill(true); }

BackgroundJob* CleaningPanel::StartFill(bool apply) {
  int marker;
  std::int64_t first, end;
  if (!CheckReady(&marker, &first, &end)) return nullptr;
  // The worker gets its own copy: the UI keeps drawing (and may edit) the original meanwhile.
  auto take = std::make_shared<TakeData>(*context_->take());
  const prep::SessionContext* session = &context_->session()->context();
  const auto method = static_cast<Method>(method_->currentData().toInt());
  const QString method_name = method_->currentText().section(' ', 0, 0);
  result_->setText("filling…");
  auto* job = BackgroundJob::Start(this, "gap fill", [=, this](const JobControl& control) -> std::function<void()> {
    auto result = std::make_shared<FillResult>(ComputeFill(*take, *session, marker, first, end, method, control));
    return [=, this] {
      const QString name = QString::fromStdString(take->lab.marker_names[marker]);
      last_result_ = QString("%1 frames %2–%3: %4 samples %5 by %6, %7 left missing")
                         .arg(name).arg(first).arg(end - 1).arg(result->filled)
                         .arg(apply ? "filled" : "would be filled").arg(method_name).arg(result->still_missing);
      // Say why, not only how many (issue 19: "0 samples filled, 48 left missing" with no reason).
      if (result->still_missing > 0 && !result->unfilled.empty()) {
        QStringList why;
        for (const std::string& reason : result->unfilled) why << QString::fromStdString(reason);
        last_result_ += ": " + why.join("; ");
      }
      result_->setText(last_result_);
      if (!context_->take() || context_->take()->id != take->id) return;  // another take opened meanwhile
      if (!apply) {
        std::vector<Eigen::Vector3f> positions(static_cast<std::size_t>(result->block.frames));
        for (std::int64_t f = 0; f < result->block.frames; ++f) positions[f] = result->block.positions.row(f).segment<3>(0).transpose();
        tracks_->SetPreview(marker, first, std::move(positions));
        emit EditFinished(last_result_);
        return;
      }
      if (result->filled > 0) {
        SampleBlock before = ReadBlock(context_->take()->lab, {marker}, first, end - first);
        const QString text = QString("fill %1 %2–%3 (%4)").arg(name).arg(first).arg(end - 1).arg(method_name);
        if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), result->block, text)))
          ShowResult("not filled: " + context_->EditsBlocked());
      }
      emit EditFinished(last_result_);
    };
  });
  connect(job, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    if (!ok) {
      result_->setText("fill failed: " + error);
      ReportError(this, "Gap fill failed", error);
    }
  });
  return job;
}

bool CleaningPanel::Delete() {
  int marker;
  std::int64_t first, end;
  if (!CheckReady(&marker, &first, &end)) return false;
  try {
    const TakeData& take = *context_->take();
    SampleBlock before = ReadBlock(take.lab, {marker}, first, end - first);
    SampleBlock after = ComputeDelete(take, marker, first, end);
    const QString text = QString("delete %1 %2–%3").arg(QString::fromStdString(take.lab.marker_names[marker])).arg(first).arg(end - 1);
    if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), std::move(after), text)))
      throw Error(context_->EditsBlocked().toStdString());
    last_result_ = text;
    result_->setText(text);
    return true;
  } catch (...) {
    ReportError(this, "Cannot delete", DescribeCurrentException());
    return false;
  }
}

bool CleaningPanel::Swap(int other) {
  int marker;
  std::int64_t first, end;
  if (!CheckReady(&marker, &first, &end)) return false;
  try {
    const TakeData& take = *context_->take();
    SampleBlock before = ReadBlock(take.lab, {marker, other}, first, end - first);
    SampleBlock after = ComputeSwap(take, marker, other, first, end);
    const QString text = QString("swap %1 and %2 %3–%4")
                             .arg(QString::fromStdString(take.lab.marker_names[marker]),
                                  QString::fromStdString(take.lab.marker_names[other]))
                             .arg(first).arg(end - 1);
    if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), std::move(after), text)))
      throw Error(context_->EditsBlocked().toStdString());
    last_result_ = text;
    result_->setText(text);
    return true;
  } catch (...) {
    ReportError(this, "Cannot swap", DescribeCurrentException());
    return false;
  }
}

BackgroundJob* CleaningPanel::Save() {
  BackgroundJob* job = SaveOpenTake(context_, this);
  if (!job) return nullptr;
  result_->setText("saving…");
  connect(job, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    if (!ok) ShowResult("save failed: " + error);
    emit EditFinished(last_result_);
  });
  return job;
}

}  // namespace facecap::viewer
