#pragma once
// The state every panel shares: the open session, the open take (markers, labels, audio), the
// current frame, the selected marker, the frame of reference and the undo stack. Panels never
// talk to each other; they change this and react to its signals, which is how a marker picked in
// the 3D view is selected in the timeline and the cleaning panel too.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QObject>
#include <QPointer>
#include <QString>

#include "acquisition/catalog/session_folder.h"
#include "core/session.h"
#include "viewer/frame_geometry.h"
#include "viewer/label_document.h"
#include "viewer/session_document.h"
#include "viewer/take_document.h"
#include "viewer/waveform.h"

class QUndoCommand;
class QUndoStack;

namespace facecap::viewer {

class BackgroundJob;
class UnsavedEdits;

class StudioContext : public QObject {
  Q_OBJECT

 public:
  explicit StudioContext(QObject* parent = nullptr);
  ~StudioContext() override;

  // Every call below that would replace the open take (OpenSession, CreateSession, OpenTake,
  // OpenTakeFile, ShowTake) first asks `guard` when the take has unsaved changes; the guard saves
  // or discards them and returns true to go on, or false to stay (the call then does nothing and
  // returns false / nullptr). The main window installs the Save / Discard / Cancel prompt
  // (viewer/unsaved_prompt.h); without a guard unsaved changes are dropped.
  void SetLeaveGuard(std::function<bool(const QString& action)> guard) { leave_guard_ = std::move(guard); }
  // True when the open take may be replaced: no unsaved changes, or the guard said so.
  bool MayLeaveTake(const QString& action);

  // Opens a session folder (fast: session.json, layout, catalog). Returns false after reporting
  // the error; the previous session stays open then.
  bool OpenSession(const std::filesystem::path& dir);
  // Creates an empty session there with `info` as its session.json (acq::CreateSession: takes/,
  // catalog.sqlite, the layout `facecap record` records into; a non-empty `prompt_file` copied in
  // as prompts.tsv, which info.prompts should name) and opens it. The details come from the New
  // session dialog (viewer/new_session_dialog.h) or acq::DefaultSessionInfo. Returns false after
  // reporting the error (an existing non-empty folder that is not a session, an unwritable place);
  // nothing is written then. With `error` given the message goes there instead of ReportError, so
  // a dialog can show it in place and stay open.
  bool CreateSession(const std::filesystem::path& dir, const core::SessionInfo& info,
                     const std::filesystem::path& prompt_file = {}, QString* error = nullptr);
  // Writes new details of the open session into its session.json (acq::UpdateSessionDetails: name,
  // actor, date, tracker, notes, emotions; an emotion with takes cannot be dropped) and emits
  // SessionDetailsChanged; the open take stays open. False with the reason in `error` (or
  // reported) when refused; nothing is written then.
  bool UpdateSessionDetails(const acq::SessionDetails& details, QString* error = nullptr);
  // Loads a take on a worker thread; TakeOpened (or TakeFailed) follows. A pending load is
  // cancelled. Returns the job (for tests and the progress display), nullptr without a session.
  // The head frame (prep's stage, ~0.8 s for an hour) follows in a second job so the markers show
  // at once; HeadFrameReady says when it is there.
  BackgroundJob* OpenTake(const std::string& take_id);
  bool head_pending() const;
  // Shows a take built in memory (a synthesised utterance, viewer/synthesis_take.h) as the open
  // take: TakeOpened and, when it has a head frame, HeadFrameReady follow at once. Pending take
  // loads are cancelled; the session stays open.
  bool ShowTake(TakeData take, std::optional<TakeLabels> labels = std::nullopt,
                std::optional<TakeAudio> audio = std::nullopt, const QString& notes = {});
  // Opens a marker file (.c3d, .trc, .tsv) on its own (LoadTakeFile) on a worker thread; TakeOpened
  // or TakeFailed follows, then HeadFrameReady when its markers matched the face layout.
  BackgroundJob* OpenTakeFile(const std::filesystem::path& file);
  // Replaces the open take's samples after an edit that changes its frames (a trim, or its
  // undo): every view rebuilds as for a newly opened take (TakeOpened, HeadFrameReady), but the
  // undo stack, labels and audio stay, and so does take.json (it describes the files on disk,
  // which only a save changes). The current frame is clamped into the take.
  void ReplaceTakeData(TakeData take);
  // Drops the open take (e.g. after the session browser deleted it).
  void CloseTake();

  SessionDocument* session() const { return session_.get(); }
  TakeData* take() const { return take_.get(); }
  TakeLabels* labels() { return labels_ ? &*labels_ : nullptr; }
  const TakeLabels* labels() const { return labels_ ? &*labels_ : nullptr; }
  const TakeAudio* audio() const { return audio_ ? &*audio_ : nullptr; }
  TakeAudio* audio() { return audio_ ? &*audio_ : nullptr; }
  const QString& take_notes() const { return take_notes_; }  // why labels/audio/head are absent
  QUndoStack* undo_stack() const { return undo_stack_; }
  // The open take's unsaved changes and their crash journal.
  UnsavedEdits* unsaved() const { return unsaved_; }

  // Every edit goes on the undo stack through these, so none lands while a save writes the files
  // or a take is still opening (the edit would be lost or saved over): then the command is
  // deleted, the reason shown, and false returned.
  bool PushEdit(QUndoCommand* command);
  void Undo();
  void Redo();
  // Why edits are refused now ("" when they are not).
  QString EditsBlocked() const;
  bool saving() const { return saving_; }
  // Set by the save (viewer/take_save.h) while it writes the open take's files.
  void SetSaving(bool saving);
  // After a save of the open take: a one-line summary for the panels.
  void NotifyTakeSaved(const QString& summary) { emit TakeSaved(summary); }

  std::int64_t frame() const { return frame_; }
  int selected_marker() const { return selected_marker_; }
  CoordinateFrame coordinates() const { return coordinates_; }
  double time_s() const;

  void SetFrame(std::int64_t frame);       // clamped; emits FrameChanged when it changes
  void SelectMarker(int marker);           // -1 = none
  void SetCoordinates(CoordinateFrame coordinates);
  // The stretch of take time every time-based view shows (the timeline, the graph pane): views
  // follow ViewRangeChanged, so zooming one zooms all. Clamped into the take, at least 50 ms wide;
  // a new take shows all of it.
  struct TimeRange {
    double t0_s = 0.0, t1_s = 0.0;
    bool empty() const { return !(t1_s > t0_s); }
    bool operator==(const TimeRange&) const = default;
  };
  const TimeRange& view_range() const { return view_range_; }
  void SetViewRange(double t0_s, double t1_s);  // emits ViewRangeChanged when it changes
  // The time selection (Praat's selection: what "play selection" plays and "zoom to selection"
  // shows), empty when nothing is selected. Clamped into the take; cleared with the take.
  const TimeRange& time_selection() const { return time_selection_; }
  void SetTimeSelection(double t0_s, double t1_s);  // t1 <= t0 clears; emits TimeSelectionChanged
  void ClearTimeSelection() { SetTimeSelection(0.0, 0.0); }
  double duration_s() const;  // the open take's duration (s), 0 without a take
  // Panels that changed take samples or labels call these so every view redraws.
  void NotifyTakeEdited();
  void NotifyLabelsEdited();
  // The takes selected in the session browser, in table order: the browser publishes them here and
  // other panels (prep's "Selected takes only") read them, so no panel calls the browser.
  const std::vector<std::string>& selected_takes() const { return selected_takes_; }
  void SetSelectedTakes(std::vector<std::string> take_ids);  // emits TakeSelectionChanged when different
  // Panels that changed the catalog (prep moving takes on) call this; the browser re-reads it.
  void NotifyCatalogChanged() { emit CatalogChanged(); }
  // Shows a short message in the status bar.
  void ShowStatus(const QString& message) { emit Status(message); }

 signals:
  void SessionOpened();
  void SessionDetailsChanged();
  void TakeOpened();
  void HeadFrameReady();
  void TakeFailed(const QString& error);
  void TakeClosed();
  void TakeSaved(const QString& summary);
  void SavingChanged(bool saving);
  void FrameChanged(std::int64_t frame);
  void MarkerSelected(int marker);
  void ViewRangeChanged();
  void TimeSelectionChanged();
  void CoordinatesChanged();
  void TakeEdited();
  void LabelsEdited();
  void TakeSelectionChanged();
  void CatalogChanged();
  void Status(const QString& message);

 private:
  std::unique_ptr<SessionDocument> session_;
  std::unique_ptr<TakeData> take_;
  std::optional<TakeLabels> labels_;
  std::optional<TakeAudio> audio_;
  QString take_notes_;
  QPointer<BackgroundJob> take_job_, head_job_;
  void StartHeadFrame();
  QUndoStack* undo_stack_ = nullptr;
  UnsavedEdits* unsaved_ = nullptr;
  std::function<bool(const QString&)> leave_guard_;
  bool saving_ = false;
  bool loading_ = false;          // a take is being opened (OpenTake, OpenTakeFile)
  std::uint64_t load_generation_ = 0;  // the newest load; an older one's result is dropped
  std::uint64_t head_generation_ = 0;  // the newest head-frame job
  std::int64_t frame_ = 0;
  int selected_marker_ = -1;
  // The selected marker's name: a take (or synthesis) opened next selects its marker of that
  // name, whatever its row there (marker orders differ between files).
  std::string selected_marker_name_;
  bool ReselectMarkerByName();  // true when the row changed
  std::vector<std::string> selected_takes_;
  CoordinateFrame coordinates_ = CoordinateFrame::kLab;
  TimeRange view_range_, time_selection_;
  void ResetTimeRanges();  // a new take or none: all of it in view, nothing selected
};

}  // namespace facecap::viewer
