#pragma once
// The open take's unsaved changes: whether there are any (the undo stack's clean state), what
// they are, and their crash journal (viewer/edit_journal.h, takes/<id>/studio_unsaved.fcj).
//
// It watches the undo stack: the first change away from the saved state writes a new journal
// holding the whole stack, every later push, undo or redo appends one record, and each record is
// fdatasync'd before the stack's signal returns, i.e. before the edit is shown as done. Back at
// the saved state (a save, an undo to it, a discard) the journal is removed. A stack that is only
// cleared (the window or the take going away without a save or a discard) keeps its journal: the
// work is not lost, it is offered again when the take is reopened.
//
// When a take is opened (TakeLoaded) it puts the take's saved label edits back on the stack below
// the clean point (so Undo reverts them), and looks at the take's journal: one whose base files
// still match is offered (RestoreAvailable → RestorePending / DiscardPending); one that does not
// match, does not parse or does not replay is renamed aside (studio_unsaved.<time>.<why>.fcj) and
// reported, never deleted.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QObject>
#include <QString>
#include <QStringList>

#include "viewer/edit_journal.h"
#include "viewer/label_document.h"
#include "viewer/take_document.h"

class QUndoStack;

namespace facecap::viewer {

class StudioContext;

// The files a take's unsaved edits are made over, whose fingerprints a journal carries: take.json,
// the markers, the unlabelled markers and the label file (when the take has labels).
std::vector<std::filesystem::path> TakeBaseFiles(const TakeData& take, const TakeLabels* labels);

class UnsavedEdits : public QObject {
  Q_OBJECT

 public:
  UnsavedEdits(StudioContext* context, QUndoStack* stack);
  ~UnsavedEdits() override;

  // The open take differs from its files (the undo stack is away from its clean point).
  bool modified() const;
  // How many commands the take is away from its files (undone saved ones count too).
  std::int64_t unsaved_count() const;
  // What a save has to write: marker samples (edits, trims) and/or the label file.
  struct Changes {
    bool markers = false;
    bool labels = false;
    std::int64_t count = 0;
    QStringList texts;  // the unsaved commands' texts (undone saved ones marked)
  };
  Changes Pending() const;

  // The open take's journal file (whether or not it exists now); empty without a session take.
  std::filesystem::path journal_path() const;
  bool journal_open() const { return writer_ != nullptr; }
  std::uint64_t journal_records() const { return writer_ ? writer_->records() : 0; }
  // Why the unsaved changes are not journalled (write error, a journal another studio holds).
  const QString& journal_problem() const { return journal_problem_; }
  double last_append_ms() const { return last_append_ms_; }
  double max_append_ms() const { return max_append_ms_; }
  std::int64_t appends() const { return appends_; }
  const std::vector<BaseFile>& base() const { return base_; }

  // StudioContext calls these: after it installed a take loaded from its folder (`base` the
  // fingerprints of its files, `probe` what its folder's journal held); after a save wrote the
  // files anew (before the stack is marked clean).
  void TakeLoaded(std::vector<BaseFile> base, JournalProbe probe);
  void SetBase(std::vector<BaseFile> base) { base_ = std::move(base); }
  // Stops watching for good (the context is being destroyed: the stack's clear then must not
  // touch the journal).
  void Detach();

  // Drops the unsaved changes: the take goes back to its saved state in memory (undo/redo to the
  // clean point, which removes the journal); when that state is no longer on the stack, the journal
  // is removed and the take closed.
  void Discard();

  // A journal offered for the open take (after RestoreAvailable), and what to do with it.
  bool has_pending() const { return pending_.has_value(); }
  std::int64_t pending_count() const;
  QString pending_time() const;  // local time of its last record, "2024-05-02 14:31:07"
  QString pending_note() const;  // e.g. a torn last record that was dropped
  // Replays it onto a fresh stack (same commands, clean point and index; the take exactly as it
  // was), still unsaved, and keeps journalling into it. False after reporting why (the journal is
  // then renamed aside and the take reopened from its files).
  bool RestorePending();
  // Deletes it (the user chose so).
  void DiscardPending();

 signals:
  void ModifiedChanged(bool modified);
  // After a journal record is durable (count = records in the file).
  void JournalWritten(qint64 records);
  // The open take has a journal to offer: has_pending() and pending_count() say what.
  void RestoreAvailable();

 private:
  void Sync();
  std::vector<JournalRecord> WholeStack() const;
  std::vector<JournalRecord> NewRecords() const;
  void WriteRecords(const std::vector<JournalRecord>& records, bool create);
  void Remember();
  void RestoreSavedLabelEdits();
  // Renames the journal at `path` to studio_unsaved.<time>.<why>.fcj; returns the new name.
  std::filesystem::path KeepAside(const std::filesystem::path& path, const std::string& why);
  void ReportKeptAside(const QString& what, const std::filesystem::path& aside);
  bool Replay(const EditJournalContents& contents, std::string* error);

  StudioContext* context_;
  QUndoStack* stack_;
  bool detached_ = false;
  bool suspended_ = false;        // replaying or restoring: the stack's signals are ours
  bool foreign_journal_ = false;  // another studio holds this take's journal
  std::unique_ptr<EditJournalWriter> writer_;
  std::vector<std::uint64_t> shadow_;  // serials of the commands the journal holds, in stack order
  std::int64_t journalled_index_ = 0;
  JournalStackState model_;       // the stack as the journal's records describe it
  std::vector<BaseFile> base_;
  std::optional<EditJournalContents> pending_;
  QString journal_problem_;
  bool last_modified_ = false;
  double last_append_ms_ = 0, max_append_ms_ = 0;
  std::int64_t appends_ = 0;
};

}  // namespace facecap::viewer
