#pragma once
// Every edit the studio makes to a take is a StudioCommand on the context's undo stack: label
// edits, marker edits (gap fill, delete, swap, relabel, assign) and trims (the whole take cut to a
// frame range). All stay in memory until the take is saved (viewer/take_save.h); while they are
// unsaved the crash journal (viewer/unsaved_edits.h) keeps them on disk.
#include <cstdint>
#include <optional>
#include <vector>

#include <QUndoCommand>

#include "core/annotation.h"
#include "core/take.h"
#include "viewer/edit_journal.h"
#include "viewer/label_history.h"
#include "viewer/sample_block.h"
#include "viewer/take_document.h"
#include "viewer/take_trim.h"
#include "viewer/waveform.h"

namespace facecap::viewer {

class StudioContext;

// The studio's commands. Each can describe itself for the crash journal, and can be pushed as
// already applied (SkipFirstRedo): label edits a reopened take's files already hold, and a
// journal's commands below its clean point, go back on the stack without being applied twice.
class StudioCommand : public QUndoCommand {
 public:
  explicit StudioCommand(const QString& text);
  void SkipFirstRedo() { skip_redo_ = true; }
  void redo() final;
  void undo() final { Undo(); }
  virtual JournalCommand ToJournal() const = 0;
  // Unique for the process (an address can be reused once a command is deleted; this cannot).
  std::uint64_t serial() const { return serial_; }

 protected:
  virtual void Redo() = 0;
  virtual void Undo() = 0;

 private:
  bool skip_redo_ = false;
  std::uint64_t serial_;
};

// One boundary move or label change in the open take's label file (in memory until saved).
class LabelEditCommand : public StudioCommand {
 public:
  LabelEditCommand(StudioContext* context, LabelEdit edit, const QString& text);
  const LabelEdit& edit() const { return edit_; }
  JournalCommand ToJournal() const override;

 protected:
  void Redo() override { Apply(true); }
  void Undo() override { Apply(false); }

 private:
  void Apply(bool forward);
  StudioContext* context_;
  LabelEdit edit_;
};

// "move phones boundary after interval 12", "relabel words interval 3 as "barnen"".
QString DescribeLabelEdit(const LabelEdit& edit);

class MarkerEditCommand : public StudioCommand {
 public:
  // `after` holds the new samples of the same markers and frames as `before`.
  MarkerEditCommand(StudioContext* context, SampleBlock before, SampleBlock after, const QString& text);
  const SampleBlock& before() const { return before_; }
  const SampleBlock& after() const { return after_; }
  JournalCommand ToJournal() const override;

 protected:
  void Redo() override { Apply(after_); }
  void Undo() override { Apply(before_); }

 private:
  void Apply(const SampleBlock& block);
  StudioContext* context_;
  SampleBlock before_, after_;
};

// Cuts the open take to `range` (TrimTakeData) and moves the labels and waveform shown with it,
// so the timeline stays in step before anything is saved. Keeps the take as it was for undo (one
// copy of the take in memory). Saving writes the trim (SaveTakeEdits with range()).
class TrimCommand : public StudioCommand {
 public:
  TrimCommand(StudioContext* context, TrimRange range, const QString& text);
  TrimRange range() const { return range_; }
  JournalCommand ToJournal() const override;

 protected:
  void Redo() override;
  void Undo() override;

 private:
  StudioContext* context_;
  TrimRange range_;
  TakeData before_;
  std::optional<TakeAudio> audio_before_;
};

}  // namespace facecap::viewer
