#pragma once
// Every edit the studio makes to a take is a QUndoCommand on the context's undo stack: label
// edits (saved to the label file at once, so the file always shows what the timeline shows) and
// marker edits (gap fill, delete, swap; kept in memory until "Save take").
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <QUndoCommand>

#include "core/annotation.h"
#include "core/take.h"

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

}  // namespace facecap::viewer
