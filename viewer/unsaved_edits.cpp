#include "viewer/unsaved_edits.h"

#include <chrono>
#include <cmath>

#include <QDateTime>
#include <QTimer>
#include <QUndoStack>

#include "core/error.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"
#include "viewer/take_edits.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

const StudioCommand* CommandAt(const QUndoStack* stack, int i) { return dynamic_cast<const StudioCommand*>(stack->command(i)); }

JournalRecord Push(const StudioCommand& command, std::int64_t position, bool in_base) {
  JournalRecord record;
  record.type = JournalRecord::Type::kPush;
  record.unix_ms = NowMs();
  record.position = position;
  record.in_base = in_base;
  record.command = command.ToJournal();
  return record;
}

JournalRecord Marker(JournalRecord::Type type, std::int64_t index = 0) {
  JournalRecord record;
  record.type = type;
  record.unix_ms = NowMs();
  record.position = index;
  return record;
}

// NaN-aware and bit-exact otherwise: replay reproduces the states exactly, so anything else
// means the journal is being replayed over different samples.
bool SamplesEqual(const SampleBlock& block, const core::Take& take) {
  for (std::int64_t f = 0; f < block.frames; ++f)
    for (std::size_t k = 0; k < block.markers.size(); ++k) {
      const int m = block.markers[k];
      if (take.flags(block.first + f, m) != block.flags(f, static_cast<Eigen::Index>(k))) return false;
      for (int c = 0; c < 3; ++c) {
        const float a = block.positions(f, static_cast<Eigen::Index>(3 * k + c));
        const float b = take.Position(block.first + f, m)(c);
        if (!(a == b || (std::isnan(a) && std::isnan(b)))) return false;
      }
    }
  return true;
}

}  // namespace

std::vector<fs::path> TakeBaseFiles(const TakeData& take, const TakeLabels* labels) {
  std::vector<fs::path> files{take.dir / "take.json", take.dir / take.info.markers,
                              take.dir / take.info.markers_unlabelled.value_or("markers_unlabelled.c3d")};
  if (labels) files.push_back(labels->source().path);
  return files;
}

UnsavedEdits::UnsavedEdits(StudioContext* context, QUndoStack* stack) : QObject(context), context_(context), stack_(stack) {
  connect(stack_, &QUndoStack::indexChanged, this, &UnsavedEdits::Sync);
  connect(stack_, &QUndoStack::cleanChanged, this, &UnsavedEdits::Sync);
}

UnsavedEdits::~UnsavedEdits() { Detach(); }

void UnsavedEdits::Detach() {
  if (detached_) return;
  detached_ = true;
  disconnect(stack_, nullptr, this, nullptr);
  writer_.reset();  // closes the file and keeps it: unsaved work survives the window
}

bool UnsavedEdits::modified() const { return context_->take() && !stack_->isClean(); }

std::int64_t UnsavedEdits::unsaved_count() const {
  if (!modified()) return 0;
  if (stack_->cleanIndex() >= 0) return std::abs(stack_->index() - stack_->cleanIndex());
  return model_.consistent && model_.unsaved > 0 ? model_.unsaved : std::max(1, stack_->index());
}

UnsavedEdits::Changes UnsavedEdits::Pending() const {
  Changes changes;
  if (!modified()) return changes;
  changes.count = unsaved_count();
  const int clean = stack_->cleanIndex(), index = stack_->index();
  const int low = clean < 0 ? 0 : std::min(clean, index), high = clean < 0 ? index : std::max(clean, index);
  for (int i = low; i < high; ++i) {
    const QUndoCommand* command = stack_->command(i);
    if (dynamic_cast<const LabelEditCommand*>(command)) changes.labels = true;
    else changes.markers = true;
    changes.texts << (i >= index ? "undo " + command->text() : command->text());
  }
  // The saved state fell off the stack (an edit after undoing saved ones): what was dropped is
  // unknown, so a save writes everything.
  if (clean < 0) changes.markers = changes.labels = true;
  if (!context_->labels()) changes.labels = false;
  return changes;
}

fs::path UnsavedEdits::journal_path() const {
  const TakeData* take = context_->take();
  if (!take || take->synthetic || take->dir.empty()) return {};
  return take->dir / kEditJournalFileName;
}

void UnsavedEdits::Remember() {
  shadow_.clear();
  for (int i = 0; i < stack_->count(); ++i)
    if (const StudioCommand* command = CommandAt(stack_, i)) shadow_.push_back(command->serial());
    else shadow_.push_back(0);
  journalled_index_ = stack_->index();
}

std::vector<JournalRecord> UnsavedEdits::WholeStack() const {
  const int clean = stack_->cleanIndex(), count = stack_->count();
  if (clean < 0) throw Error("the saved state is no longer on the undo stack; save the take to make its edits crash-safe again");
  std::vector<JournalRecord> records;
  for (int i = 0; i <= count; ++i) {
    if (i == clean) records.push_back(Marker(JournalRecord::Type::kClean));
    if (i == count) break;
    const StudioCommand* command = CommandAt(stack_, i);
    if (!command) throw Error("the undo stack holds an edit the journal does not know: " + stack_->text(i).toStdString());
    records.push_back(Push(*command, i, i < clean));
  }
  if (stack_->index() != count) records.push_back(Marker(JournalRecord::Type::kIndex, stack_->index()));
  return records;
}

std::vector<JournalRecord> UnsavedEdits::NewRecords() const {
  const int count = stack_->count();
  int first_new = 0;
  while (first_new < count && first_new < static_cast<int>(shadow_.size()) && CommandAt(stack_, first_new) &&
         CommandAt(stack_, first_new)->serial() == shadow_[first_new])
    ++first_new;
  std::vector<JournalRecord> records;
  for (int i = first_new; i < count; ++i) {
    const StudioCommand* command = CommandAt(stack_, i);
    if (!command) throw Error("the undo stack holds an edit the journal does not know: " + stack_->text(i).toStdString());
    records.push_back(Push(*command, i, false));
  }
  const std::int64_t index_after = first_new < count ? count : journalled_index_;
  if (stack_->index() != index_after) records.push_back(Marker(JournalRecord::Type::kIndex, stack_->index()));
  return records;
}

void UnsavedEdits::Sync() {
  if (detached_ || suspended_) return;
  const bool now = modified();
  if (!now) {
    if (writer_) {
      // A cleared stack (the take or the window going away unsaved) is not a save or a discard:
      // the journal stays for the next opening. Back at the saved state, it goes.
      if (stack_->count() == 0) writer_->Close();
      else writer_->Remove();
      writer_.reset();
    }
    model_ = {};
    Remember();
    if (!foreign_journal_) journal_problem_.clear();
  } else {
    const fs::path path = journal_path();
    try {
      const bool create = !writer_;
      std::vector<JournalRecord> records = create ? WholeStack() : NewRecords();
      if (create) model_ = {};
      for (const JournalRecord& record : records) model_.Apply(record);
      Remember();
      if (!path.empty() && !foreign_journal_) WriteRecords(records, create);
    } catch (...) {
      Remember();
      const QString problem = DescribeCurrentException(QString::fromStdString(path.string()));
      if (problem != journal_problem_)
        ReportError(nullptr, "Unsaved edits are not crash-safe",
                    "The unsaved edits could not be written to their journal: " + problem + ". Save the take to keep them.");
      journal_problem_ = problem;
      writer_.reset();
    }
  }
  if (now != last_modified_ || now) emit ModifiedChanged(now);
  last_modified_ = now;
}

void UnsavedEdits::WriteRecords(const std::vector<JournalRecord>& records, bool create) {
  const TakeData* take = context_->take();
  const fs::path path = journal_path();
  const auto start = std::chrono::steady_clock::now();
  if (create) {
    // A journal that was never answered (or left by an earlier version) is someone's work.
    if (fs::exists(path)) ReportKeptAside("was still there when new edits began", KeepAside(path, "kept"));
    pending_.reset();
    writer_ = EditJournalWriter::Create(path, take->id, base_, records);
  } else {
    for (const JournalRecord& record : records) writer_->Append(record);
  }
  if (records.empty()) return;
  last_append_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  max_append_ms_ = std::max(max_append_ms_, last_append_ms_);
  ++appends_;
  journal_problem_.clear();
  emit JournalWritten(static_cast<qint64>(writer_->records()));
}

fs::path UnsavedEdits::KeepAside(const fs::path& path, const std::string& why) {
  const std::string stamp = QDateTime::currentDateTime().toString("yyyyMMdd-HHmmss").toStdString();
  fs::path aside;
  for (int n = 1;; ++n) {
    aside = path.parent_path() / ("studio_unsaved." + stamp + (n > 1 ? "-" + std::to_string(n) : "") + "." + why + ".fcj");
    if (!fs::exists(aside)) break;
  }
  std::error_code error;
  fs::rename(path, aside, error);
  if (error) throw IoError("cannot rename " + path.string() + " aside: " + error.message());
  return aside;
}

void UnsavedEdits::ReportKeptAside(const QString& what, const fs::path& aside) {
  const TakeData* take = context_->take();
  ReportError(nullptr, "Unsaved edits not restored",
              QString("The unsaved-edits journal of take %1 %2. It was not replayed; it is kept as %3.")
                  .arg(take ? QString::fromStdString(take->id) : QString(), what, QString::fromStdString(aside.string())));
}

void UnsavedEdits::TakeLoaded(std::vector<BaseFile> base, JournalProbe probe) {
  writer_.reset();
  pending_.reset();
  foreign_journal_ = false;
  journal_problem_.clear();
  base_ = std::move(base);
  model_ = {};
  RestoreSavedLabelEdits();
  Remember();
  last_modified_ = modified();
  const TakeData* take = context_->take();
  if (probe.exists && take) {
    try {
      if (probe.in_use) {
        foreign_journal_ = true;
        journal_problem_ = QString("another facecap-studio holds the unsaved-edits journal of take %1 (%2): edits made here "
                                   "are not journalled")
                               .arg(QString::fromStdString(take->id), QString::fromStdString(probe.path.string()));
        context_->ShowStatus(journal_problem_);
      } else if (!probe.problem.empty()) {
        ReportKeptAside("cannot be read (" + QString::fromStdString(probe.problem) + ")", KeepAside(probe.path, "unreadable"));
      } else {
        const EditJournalContents& contents = *probe.contents;
        const JournalStackState state = contents.State();
        std::string why;
        if (contents.take_id != take->id) why = "belongs to take " + contents.take_id;
        else if (std::string mismatch = DescribeBaseMismatch(contents.base, base_); !mismatch.empty())
          why = "was made over files that have changed since: " + mismatch;
        else if (!state.consistent) why = "does not describe an undo stack (" + state.problem + ")";
        if (!why.empty()) {
          ReportKeptAside(QString::fromStdString(why), KeepAside(probe.path, "stale"));
        } else if (state.unsaved == 0) {
          fs::remove(probe.path);
          context_->ShowStatus(QString("the unsaved-edits journal of take %1 held no unsaved change: removed").arg(QString::fromStdString(take->id)));
        } else {
          pending_ = contents;
          const std::string id = take->id;
          // From the event loop, and after the head frame: a replayed trim must not race the
          // head-frame job, which writes its result into the take by frame.
          auto offer = [this, id] {
            if (pending_ && context_->take() && context_->take()->id == id) emit RestoreAvailable();
          };
          QTimer::singleShot(0, this, [this, offer] {
            if (context_->head_pending()) connect(context_, &StudioContext::HeadFrameReady, this, offer, Qt::SingleShotConnection);
            else offer();
          });
        }
      }
    } catch (...) {
      ReportError(nullptr, "Unsaved edits not restored", DescribeCurrentException(QString::fromStdString(probe.path.string())));
    }
  }
  emit ModifiedChanged(modified());
}

void UnsavedEdits::RestoreSavedLabelEdits() {
  const TakeData* take = context_->take();
  TakeLabels* labels = context_->labels();
  if (!take || !labels || take->synthetic || !context_->session()) return;
  std::optional<SavedLabelEdits> saved;
  try {
    saved = SavedLabelEditsOf(take->info);
  } catch (const Error& error) {
    context_->ShowStatus(QString("take %1: %2").arg(QString::fromStdString(take->id), error.what()));
    return;
  }
  if (!saved || saved->edits.empty()) return;
  const std::string file = labels->source().path.lexically_relative(context_->session()->dir()).generic_string();
  const auto note = [&](const std::string& why) {
    context_->ShowStatus(QString::fromStdString("the saved label edits of take " + take->id + " stay saved but cannot be undone: " + why));
  };
  if (saved->file != file) return note("they are in " + saved->file + ", the take's labels now come from " + file);
  // Taken back one by one, newest first, they must lead to the file as it was before the studio.
  core::Annotation check = labels->annotation();
  for (auto it = saved->edits.rbegin(); it != saved->edits.rend(); ++it) {
    std::string why;
    if (!LabelEditFits(check, *it, false, &why)) return note(file + " changed since: " + why);
    ApplyLabelEdit(check, *it, false);
  }
  suspended_ = true;
  for (const LabelEdit& edit : saved->edits) {
    auto* command = new LabelEditCommand(context_, edit, DescribeLabelEdit(edit) + " (saved)");
    command->SkipFirstRedo();
    stack_->push(command);
  }
  stack_->setClean();
  suspended_ = false;
}

std::int64_t UnsavedEdits::pending_count() const { return pending_ ? pending_->State().unsaved : 0; }

QString UnsavedEdits::pending_time() const {
  if (!pending_) return {};
  return QDateTime::fromMSecsSinceEpoch(pending_->last_unix_ms).toString("yyyy-MM-dd HH:mm:ss");
}

QString UnsavedEdits::pending_note() const {
  if (!pending_ || pending_->stop_reason.empty()) return {};
  return "Its last record was incomplete and was dropped (" + QString::fromStdString(pending_->stop_reason) +
         "): that change had not been shown as done.";
}

void UnsavedEdits::DiscardPending() {
  if (!pending_) return;
  pending_.reset();
  std::error_code error;
  fs::remove(journal_path(), error);
  context_->ShowStatus("unsaved edits discarded");
}

bool UnsavedEdits::Replay(const EditJournalContents& contents, std::string* error) {
  TakeData* take = context_->take();
  stack_->clear();
  int n = 0;
  for (const JournalRecord& record : contents.records) {
    ++n;
    if (record.type == JournalRecord::Type::kClean) {
      stack_->setClean();
      continue;
    }
    if (record.type == JournalRecord::Type::kIndex || stack_->index() != record.position)
      stack_->setIndex(static_cast<int>(record.position));
    if (record.type == JournalRecord::Type::kIndex) continue;
    const JournalCommand& journalled = record.command;
    const QString text = QString::fromStdString(journalled.text);
    const auto fail = [&](const std::string& why) {
      *error = "record " + std::to_string(n) + " (" + journalled.text + "): " + why;
      return false;
    };
    take = context_->take();
    StudioCommand* command = nullptr;
    switch (journalled.kind) {
      case JournalCommand::Kind::kMarkerEdit: {
        const SampleBlock& before = journalled.before;
        for (int m : before.markers)
          if (m >= take->lab.marker_count()) return fail("no marker " + std::to_string(m) + " in the take");
        if (before.first + before.frames > take->frames()) return fail("frames past the end of the take");
        // Checked for edits still to apply: their samples must be those the edit was made on.
        if (!record.in_base && !SamplesEqual(before, take->lab)) return fail("the take's samples there are not those the edit started from");
        command = new MarkerEditCommand(context_, journalled.before, journalled.after, text);
        break;
      }
      case JournalCommand::Kind::kTrim:
        if (record.in_base) return fail("a trim cannot be part of the saved files' state");
        if (journalled.trim.end > take->frames()) return fail("the trim reaches past the end of the take");
        command = new TrimCommand(context_, journalled.trim, text);
        break;
      case JournalCommand::Kind::kLabelEdit: {
        if (!context_->labels()) return fail("the take has no labels now");
        std::string why;
        if (!record.in_base && !LabelEditFits(context_->labels()->annotation(), journalled.label, true, &why)) return fail(why);
        command = new LabelEditCommand(context_, journalled.label, text);
        break;
      }
    }
    if (record.in_base) command->SkipFirstRedo();
    stack_->push(command);
  }
  return true;
}

bool UnsavedEdits::RestorePending() {
  if (!pending_ || !context_->take()) return false;
  const EditJournalContents contents = std::move(*pending_);
  pending_.reset();
  const fs::path path = journal_path();
  const std::string id = context_->take()->id;
  std::string error;
  bool ok = false;
  suspended_ = true;
  try {
    ok = Replay(contents, &error);
  } catch (...) {
    error = DescribeCurrentException().toStdString();
  }
  if (!ok) {
    stack_->clear();
    suspended_ = false;
    try {
      ReportKeptAside("does not replay onto the take (" + QString::fromStdString(error) + ")", KeepAside(path, "unreplayable"));
    } catch (...) {
      ReportError(nullptr, "Unsaved edits not restored", DescribeCurrentException(QString::fromStdString(path.string())));
    }
    context_->OpenTake(id);  // the samples in memory are partly replayed: read the files again
    return false;
  }
  suspended_ = false;
  model_ = {};
  for (const JournalRecord& record : contents.records) model_.Apply(record);
  Remember();
  last_modified_ = modified();
  try {
    // The same records in a fresh file: a torn last record is dropped and appends go on after it.
    writer_ = EditJournalWriter::Create(path, id, contents.base, contents.records);
    journal_problem_.clear();
  } catch (...) {
    journal_problem_ = DescribeCurrentException(QString::fromStdString(path.string()));
    ReportError(nullptr, "Unsaved edits are not crash-safe", journal_problem_);
  }
  context_->ShowStatus(QString("restored %1 unsaved edits of take %2").arg(unsaved_count()).arg(QString::fromStdString(id)));
  emit ModifiedChanged(modified());
  return true;
}

void UnsavedEdits::Discard() {
  if (!modified()) return;
  const int clean = stack_->cleanIndex();
  if (clean >= 0) {
    stack_->setIndex(clean);  // back to the files' state; Sync removes the journal
    return;
  }
  if (writer_) writer_->Remove();
  writer_.reset();
  context_->CloseTake();
}

}  // namespace facecap::viewer
