#pragma once
// Every edit the studio makes to a take is a QUndoCommand on the context's undo stack: label
// edits (saved to the label file at once, so the file always shows what the timeline shows) and
// marker edits (gap fill, delete, swap, relabel, assign; kept in memory until "Save take") and
// trims (the whole take cut to a frame range; also kept until "Save take").
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <QUndoCommand>

#include "core/annotation.h"
#include "core/take.h"
#include "viewer/take_document.h"
#include "viewer/take_trim.h"
#include "viewer/waveform.h"

namespace facecap::viewer {

class StudioContext;

class LabelEditCommand : public QUndoCommand {
 public:
  LabelEditCommand(StudioContext* context, core::Annotation before, core::Annotation after, const QString& text);
  void redo() override { Apply(after_); }
  void undo() override { Apply(before_); }

 private:
  void Apply(const core::Annotation& annotation);
  StudioContext* context_;
  core::Annotation before_, after_;
};

// The samples of some markers over frames [first, first + frames): positions and flags.
struct SampleBlock {
  std::vector<int> markers;
  std::int64_t first = 0, frames = 0;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> positions;  // frames × 3·markers
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> flags;  // frames × markers
};
SampleBlock ReadBlock(const core::Take& take, std::vector<int> markers, std::int64_t first, std::int64_t frames);
void WriteBlock(const SampleBlock& block, core::Take& take);

class MarkerEditCommand : public QUndoCommand {
 public:
  // `after` holds the new samples of the same markers and frames as `before`.
  MarkerEditCommand(StudioContext* context, SampleBlock before, SampleBlock after, const QString& text);
  void redo() override { Apply(after_); }
  void undo() override { Apply(before_); }

 private:
  void Apply(const SampleBlock& block);
  StudioContext* context_;
  SampleBlock before_, after_;
};

// Cuts the open take to `range` (TrimTakeData) and moves the labels and waveform shown with it,
// so the timeline stays in step before anything is saved. Keeps the take as it was for undo (one
// copy of the take in memory). Saving writes the trim (SaveTakeEdits with range()).
class TrimCommand : public QUndoCommand {
 public:
  TrimCommand(StudioContext* context, TrimRange range, const QString& text);
  void redo() override;
  void undo() override;
  TrimRange range() const { return range_; }

 private:
  StudioContext* context_;
  TrimRange range_;
  TakeData before_;
  std::optional<TakeAudio> audio_before_;
};

}  // namespace facecap::viewer
