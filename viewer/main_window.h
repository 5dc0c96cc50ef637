#pragma once
// The studio window: the 3D view and the panel tabs side by side, the timeline below. Panels are
// independent widgets over one StudioContext; a new panel is one AddPanel call in
// main_window.cpp.
#include <QMainWindow>
#include <QString>

class QAction;
class QDockWidget;
class QLabel;
class QProgressBar;
class QTabWidget;

namespace facecap::viewer {

class BackgroundJob;
class CleaningPanel;
class FaceView;
class GapManager;
class GraphPane;
class MarkerView;
class PrepPanel;
class RecordingPanel;
class SessionBrowser;
class StudioContext;
class TimelinePanel;
class TrainingPanel;
class VideoExport;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  StudioContext* context() const { return context_; }
  MarkerView* marker_view() const { return marker_view_; }
  // The talking head beside the 3D view (viewer/face_view.h); nullptr in a build without the
  // renderer (FACECAP_BUILD_RENDER=OFF).
  FaceView* face_view() const { return face_view_; }
  TimelinePanel* timeline() const { return timeline_; }
  SessionBrowser* browser() const { return browser_; }
  CleaningPanel* cleaning() const { return cleaning_; }
  GapManager* gaps() const { return gaps_; }
  RecordingPanel* recording() const { return recording_; }
  PrepPanel* prep() const { return prep_; }
  TrainingPanel* training() const { return training_; }
  QTabWidget* panels() const { return panels_; }
  // The graph pane (viewer/graph_pane.h) in its dock under the window, hidden until View ▸ Graph
  // (G) shows it; a drag on it gives the cleaning panel its range.
  GraphPane* graph() const { return graph_; }
  QDockWidget* graph_dock() const { return graph_dock_; }

  // Shows the panel named in studio_options.h kPanelNames; false for an unknown name.
  bool ShowPanel(const QString& name);
  void AddPanel(const QString& name, const QString& title, QWidget* panel);
  // Writes the open take's markers (with unsaved edits) as C3D, TRC or QTM TSV by extension, on a
  // worker thread; nullptr without a take.
  BackgroundJob* ExportTake(const QString& path);
  // A video of the 3D view (.mp4/.mov/.mkv: H.264 with the take's sound) over `frames` frames from
  // `first` (-1 = to the end) of the open take or synthesised utterance, with progress in the
  // status bar; the selected marker's halo only with `show_selection`. nullptr after reporting an
  // error (no take, a bad name, a studio built without the renderer).
  VideoExport* ExportVideo(const QString& path, qint64 first = 0, qint64 frames = -1, bool show_selection = false);
  // File ▸ Save take (Ctrl+S), enabled while the open take has unsaved changes.
  QAction* save_action() const { return save_action_; }
  QAction* quit_action() const { return quit_action_; }
  QAction* revert_action() const { return revert_action_; }
  // The status bar's "take X: N unsaved changes" (empty when there are none).
  QLabel* unsaved_label() const { return unsaved_label_; }

 protected:
  // Closing the window (its close button, File ▸ Quit / Ctrl+Q, or an application quit, which
  // closes every window first) asks about unsaved changes; Cancel keeps the window open.
  void closeEvent(QCloseEvent* event) override;

 private:
  // Title "facecap-studio — <session> — <take>[*]", the modified mark, the take's row, the
  // status line and the Save action, from the undo stack's clean state.
  void ShowModified();
  void BuildMenus();
  void ChooseSession();
  // File ▸ New session…: asks for a new (or empty) folder and creates the session there.
  void ChooseNewSession();

  StudioContext* context_;
  MarkerView* marker_view_;
  FaceView* face_view_ = nullptr;
  TimelinePanel* timeline_;
  SessionBrowser* browser_;
  CleaningPanel* cleaning_ = nullptr;
  GapManager* gaps_ = nullptr;
  RecordingPanel* recording_ = nullptr;
  PrepPanel* prep_ = nullptr;
  TrainingPanel* training_ = nullptr;
  GraphPane* graph_ = nullptr;
  QDockWidget* graph_dock_ = nullptr;
  QTabWidget* panels_;
  QProgressBar* progress_;
  QLabel* unsaved_label_ = nullptr;
  QAction* save_action_ = nullptr;
  QAction* quit_action_ = nullptr;
  QAction* revert_action_ = nullptr;
  QAction* video_selection_action_ = nullptr;  // File ▸ Videos show the selected marker
};

}  // namespace facecap::viewer
