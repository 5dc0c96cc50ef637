#pragma once
// The cleaning panel: for the selected marker and a frame range, fill (prep's PCHIP or
// correlation fill, with a preview on the timeline curves), delete, swap with another marker,
// relabel as another marker, assign an unlabelled track (markers_unlabelled.c3d) to a marker, or
// trim the take to the range; every edit is undoable (the context's QUndoStack, also Edit ▸
// Undo/Redo); "Save take" writes the take (SaveOpenTake: markers.c3d, take.json's flags and
// history entries, the label file), "Revert to recorded…" brings back the recorded take.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <QWidget>

#include "viewer/cleaning_ops.h"

class QComboBox;
class QFormLayout;
class QLabel;
class QPushButton;
class QSpinBox;
class QUndoCommand;
class QUndoView;

namespace facecap::viewer {

class BackgroundJob;
class StudioContext;
class TimelineTracks;

class CleaningPanel : public QWidget {
  Q_OBJECT

 public:
  CleaningPanel(StudioContext* context, TimelineTracks* tracks, QWidget* parent = nullptr);

  void SetRange(std::int64_t first, std::int64_t end);  // [first, end)
  // Selects the selected marker's gap at (or after) the current frame; false when it has none.
  bool SelectGapAtCursor();
  void SetMethod(prep::GapFillOptions::Method method);
  // Each runs the edit (fill: on a worker thread) and pushes it on the undo stack. The returned
  // job (fill, save) finishes with Finished; nullptr when nothing could start (reported).
  BackgroundJob* Preview();
  BackgroundJob* Fill();
  bool Delete();
  bool Swap(int other_marker);
  // What to do when a relabel or an assignment would overwrite samples the target already has:
  // ask (a dialog; refused when errors are headless, i.e. in tests), refuse, or overwrite.
  enum class Overwrite { kAsk, kRefuse, kOverwrite };
  // The selected marker's samples in the range move to `target_marker` (ComputeRelabel).
  bool Relabel(int target_marker, Overwrite overwrite = Overwrite::kAsk);
  // Unlabelled track `track` (index in the take's markers_unlabelled.c3d) goes to `target_marker`
  // over the range (ComputeAssign).
  bool Assign(int track, int target_marker, Overwrite overwrite = Overwrite::kAsk);
  // Keeps only the range's frames (TrimCommand); refused with a reason when CheckTrim says so.
  bool Trim();
  // The unlabelled tracks with samples in the range, as the panel lists them (track index, text).
  std::vector<std::pair<int, QString>> ListedTracks() const;
  BackgroundJob* Save();
  bool dirty() const;
  const QString& last_result() const { return last_result_; }

 signals:
  void EditFinished(const QString& result);

 private:
  BackgroundJob* StartFill(bool apply);
  bool CheckReady(int* marker, std::int64_t* first, std::int64_t* end);
  void OnSelectionChanged();
  // The relabel, unlabelled-track and trim rows (cleaning_panel_edits.cpp).
  void AddMoreEditRows(QFormLayout* form);
  void FillMarkerLists();
  void RefreshUnlabelled();
  bool ConfirmOverwrite(Overwrite overwrite, std::int64_t samples, const QString& target);
  void ShowResult(const QString& text);
  // After the undo stack moved to `index`: an undo or redo replaces the result line ("undone: …",
  // "redone: …") so it never describes an edit that is no longer in effect; a new edit leaves it
  // to that edit's own message; a cleared stack (another take) empties it.
  void ShowStackMove(int index);

  StudioContext* context_;
  TimelineTracks* tracks_;
  QLabel* marker_;
  QSpinBox *first_, *last_;
  QComboBox *method_, *swap_with_, *relabel_to_ = nullptr, *unlabelled_ = nullptr, *assign_to_ = nullptr;
  QLabel* unlabelled_note_ = nullptr;
  QPushButton* assign_ = nullptr;
  QLabel* result_;
  QUndoView* history_;
  QString last_result_;
  int stack_index_ = 0;
  // The command a redo would apply next (compared, never dereferenced): tells a redo from a push.
  const QUndoCommand* next_command_ = nullptr;
};

}  // namespace facecap::viewer
