#include "viewer/take_edits.h"

#include <algorithm>
#include <cmath>

#include "viewer/error_report.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

LabelEditCommand::LabelEditCommand(StudioContext* context, core::Annotation before, core::Annotation after,
                                   const QString& text)
    : QUndoCommand(text), context_(context), before_(std::move(before)), after_(std::move(after)) {}

void LabelEditCommand::Apply(const core::Annotation& annotation) {
  TakeLabels* labels = context_->labels();
  if (!labels) return;
  labels->set_annotation(annotation);
  try {
    labels->Save();
  } catch (...) {
    ReportError(nullptr, "Cannot save the labels", DescribeCurrentException(QString::fromStdString(labels->source().path.string())));
  }
  context_->NotifyLabelsEdited();
}

SampleBlock ReadBlock(const core::Take& take, std::vector<int> markers, std::int64_t first, std::int64_t frames) {
  SampleBlock block;
  block.markers = std::move(markers);
  block.first = first;
  block.frames = frames;
  const auto n = static_cast<Eigen::Index>(block.markers.size());
  block.positions.resize(frames, 3 * n);
  block.flags.resize(frames, n);
  for (std::int64_t f = 0; f < frames; ++f)
    for (Eigen::Index k = 0; k < n; ++k) {
      block.positions.row(f).segment<3>(3 * k) = take.Position(first + f, block.markers[k]).transpose();
      block.flags(f, k) = take.flags(first + f, block.markers[k]);
    }
  return block;
}

void WriteBlock(const SampleBlock& block, core::Take& take) {
  for (std::int64_t f = 0; f < block.frames; ++f)
    for (std::size_t k = 0; k < block.markers.size(); ++k) {
      const int m = block.markers[k];
      const std::int64_t row = block.first + f;
      take.Position(row, m) = block.positions.row(f).segment<3>(3 * k).transpose();
      take.flags(row, m) = block.flags(f, k);
      if (!take.IsPresent(row, m)) take.SetMissing(row, m);
    }
}

MarkerEditCommand::MarkerEditCommand(StudioContext* context, SampleBlock before, SampleBlock after, const QString& text)
    : QUndoCommand(text), context_(context), before_(std::move(before)), after_(std::move(after)) {}

void MarkerEditCommand::Apply(const SampleBlock& block) {
  TakeData* take = context_->take();
  if (!take) return;
  WriteBlock(block, take->lab);
  for (int m : block.markers) take->UpdateHead(m, block.first, block.first + block.frames);
  context_->NotifyTakeEdited();
}

TrimCommand::TrimCommand(StudioContext* context, TrimRange range, const QString& text)
    : QUndoCommand(text), context_(context), range_(range), before_(*context->take()) {
  if (const TakeAudio* audio = context->audio()) audio_before_ = *audio;
}

void TrimCommand::redo() {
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

void TrimCommand::undo() {
  if (TakeLabels* labels = context_->labels()) labels->ShiftTakeTime(-range_.first / before_.rate_hz(), before_.lab.duration_s());
  if (TakeAudio* audio = context_->audio(); audio && audio_before_) *audio = *audio_before_;
  context_->ReplaceTakeData(before_);
  context_->NotifyLabelsEdited();
}

}  // namespace facecap::viewer
