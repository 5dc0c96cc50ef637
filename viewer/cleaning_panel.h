#pragma once
// The cleaning panel: for the selected marker and a frame range, fill (prep's PCHIP or
// correlation fill, with a preview on the timeline curves), delete, or swap with another marker;
// every edit is undoable (the context's QUndoStack, also Edit ▸ Undo/Redo); "Save take" writes
// markers.c3d and take.json (flags and a history entry).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <QWidget>

#include "viewer/cleaning_ops.h"

class QComboBox;
class QLabel;
class QPushButton;
class QSpinBox;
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
  BackgroundJob* Save();
  bool dirty() const;
  const QString& last_result() const { return last_result_; }

 signals:
  void EditFinished(const QString& result);

 private:
  BackgroundJob* StartFill(bool apply);
  bool CheckReady(int* marker, std::int64_t* first, std::int64_t* end);
  void OnSelectionChanged();

  StudioContext* context_;
  TimelineTracks* tracks_;
  QLabel* marker_;
  QSpinBox *first_, *last_;
  QComboBox *method_, *swap_with_;
  QLabel* result_;
  QUndoView* history_;
  QString last_result_;
};

}  // namespace facecap::viewer
