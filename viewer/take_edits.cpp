#include "viewer/take_edits.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "viewer/error_report.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

namespace {
std::atomic<std::uint64_t> next_serial{1};
}  // namespace

StudioCommand::StudioCommand(const QString& text) : QUndoCommand(text), serial_(next_serial++) {}

void StudioCommand::redo() {
  if (skip_redo_) {
    skip_redo_ = false;
    return;
  }
  Redo();
}

LabelEditCommand::LabelEditCommand(StudioContext* context, LabelEdit edit, const QString& text)
    : StudioCommand(text), context_(context), edit_(std::move(edit)) {}

void LabelEditCommand::Apply(bool forward) {
  TakeLabels* labels = context_->labels();
  if (!labels) return;
  try {
    labels->Apply(edit_, forward);
  } catch (...) {
    ReportError(nullptr, "Cannot change the labels", DescribeCurrentException(QString::fromStdString(labels->source().path.string())));
  }
  context_->NotifyLabelsEdited();
}

JournalCommand LabelEditCommand::ToJournal() const {
  JournalCommand command;
  command.kind = JournalCommand::Kind::kLabelEdit;
  command.text = text().toStdString();
  command.label = edit_;
  return command;
}

QString DescribeLabelEdit(const LabelEdit& edit) {
  const QString tier = QString::fromStdString(edit.tier);
  const auto text = [](const std::string& s) { return QString::fromStdString(s); };
  const auto seconds = [](double t) { return QString::number(t, 'f', 3); };
  using Kind = LabelEdit::Kind;
  switch (edit.kind) {
    case Kind::kBoundary: return QString("move %1 boundary after interval %2").arg(tier).arg(edit.index);
    case Kind::kLabel: return QString("relabel %1 interval %2 as \"%3\"").arg(tier).arg(edit.index).arg(text(edit.new_label));
    case Kind::kAddBoundary: return QString("add %1 boundary at %2 s").arg(tier, seconds(edit.new_s));
    case Kind::kRemoveBoundary: return QString("remove %1 boundary after interval %2").arg(tier).arg(edit.index);
    case Kind::kInsertTier:
      return QString("insert %1 tier \"%2\"")
          .arg(edit.tier_content && edit.tier_content->kind == core::TierKind::kPoint ? "point" : "interval", tier);
    case Kind::kRemoveTier: return QString("remove tier \"%1\"").arg(tier);
    case Kind::kRenameTier: return QString("rename tier \"%1\" to \"%2\"").arg(tier, text(edit.new_name));
    case Kind::kAddPoint: return QString("add %1 point at %2 s").arg(tier, seconds(edit.new_s));
    case Kind::kRemovePoint: return QString("remove %1 point %2").arg(tier).arg(edit.index);
    case Kind::kMovePoint: return QString("move %1 point %2").arg(tier).arg(edit.index);
    case Kind::kPointLabel: return QString("relabel %1 point %2 as \"%3\"").arg(tier).arg(edit.index).arg(text(edit.new_label));
  }
  return "label edit";
}

MarkerEditCommand::MarkerEditCommand(StudioContext* context, SampleBlock before, SampleBlock after, const QString& text)
    : StudioCommand(text), context_(context), before_(std::move(before)), after_(std::move(after)) {}

void MarkerEditCommand::Apply(const SampleBlock& block) {
  TakeData* take = context_->take();
  if (!take) return;
  WriteBlock(block, take->lab);
  for (int m : block.markers) take->UpdateHead(m, block.first, block.first + block.frames);
  context_->NotifyTakeEdited();
}

JournalCommand MarkerEditCommand::ToJournal() const {
  JournalCommand command;
  command.kind = JournalCommand::Kind::kMarkerEdit;
  command.text = text().toStdString();
  command.before = before_;
  command.after = after_;
  return command;
}

TrimCommand::TrimCommand(StudioContext* context, TrimRange range, const QString& text)
    : StudioCommand(text), context_(context), range_(range), before_(*context->take()) {
  if (const TakeAudio* audio = context->audio()) audio_before_ = *audio;
}

JournalCommand TrimCommand::ToJournal() const {
  JournalCommand command;
  command.kind = JournalCommand::Kind::kTrim;
  command.text = text().toStdString();
  command.trim = range_;
  return command;
}

void TrimCommand::Redo() {
  const double shift_s = range_.first / before_.rate_hz();
  const double duration_s = range_.frames() / before_.rate_hz();
  if (TakeLabels* labels = context_->labels()) labels->ShiftTakeTime(shift_s, duration_s);
  if (TakeAudio* audio = context_->audio()) {
    // Envelope buckets are take time from frame 0: drop those before the new frame 0.
    for (Envelope& channel : audio->channels) {
      const auto drop = std::min(channel.min.size(), static_cast<std::size_t>(std::llround(shift_s * channel.buckets_per_s)));
      const auto keep = std::min(channel.min.size() - drop, static_cast<std::size_t>(std::ceil(duration_s * channel.buckets_per_s)));
      channel.min = std::vector<float>(channel.min.begin() + drop, channel.min.begin() + drop + keep);
      channel.max = std::vector<float>(channel.max.begin() + drop, channel.max.begin() + drop + keep);
    }
    audio->duration_s = duration_s;
  }
  context_->ReplaceTakeData(TrimTakeData(before_, range_.first, range_.end));
  context_->NotifyLabelsEdited();
}

void TrimCommand::Undo() {
  if (TakeLabels* labels = context_->labels()) labels->ShiftTakeTime(-range_.first / before_.rate_hz(), before_.lab.duration_s());
  if (TakeAudio* audio = context_->audio(); audio && audio_before_) *audio = *audio_before_;
  context_->ReplaceTakeData(before_);
  context_->NotifyLabelsEdited();
}

}  // namespace facecap::viewer
