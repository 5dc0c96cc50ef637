#include "viewer/main_window.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QFileDialog>
#include <QLabel>
#include <QMenuBar>
#include <QProgressBar>
#include <QScrollArea>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>
#include <QTabWidget>
#include <QUndoStack>

#include "core/io/registry.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#ifdef FACECAP_HAVE_FACE_VIEW
#include "viewer/face_view.h"
#endif
#include "viewer/gap_manager.h"
#include "viewer/graph_pane.h"
#include "viewer/marker_view.h"
#include "viewer/new_session_dialog.h"
#include "viewer/prep_panel.h"
#include "viewer/recording_panel.h"
#include "viewer/session_browser.h"
#include "viewer/session_details_dialog.h"
#include "viewer/studio_context.h"
#include "viewer/take_save.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_panel.h"
#include "viewer/training_panel.h"
#include "viewer/unsaved_edits.h"
#include "viewer/unsaved_prompt.h"
#ifdef FACECAP_HAVE_FACE_VIEW
#include "viewer/video_export.h"
#endif
#include "viewer/wheel_guard.h"

namespace facecap::viewer {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), context_(new StudioContext(this)) {
  setWindowTitle("facecap-studio");
  auto* vertical = new QSplitter(Qt::Vertical, this);
  auto* horizontal = new QSplitter(Qt::Horizontal, vertical);
  marker_view_ = new MarkerView(context_, horizontal);
  panels_ = new QTabWidget(horizontal);
  panels_->setObjectName("panels");
  horizontal->addWidget(marker_view_);
#ifdef FACECAP_HAVE_FACE_VIEW
  // Beside the 3D view; it shows itself when it has faces to play.
  face_view_ = new FaceView(context_, horizontal);
  face_view_->hide();
  horizontal->addWidget(face_view_);
#endif
  horizontal->addWidget(panels_);
  for (int i = 0; i < horizontal->count(); ++i) horizontal->setStretchFactor(i, horizontal->widget(i) == marker_view_ ? 3 : 2);
  timeline_ = new TimelinePanel(context_, vertical);
  vertical->addWidget(horizontal);
  vertical->addWidget(timeline_);
  vertical->setStretchFactor(0, 3);
  vertical->setStretchFactor(1, 2);
  setCentralWidget(vertical);

  browser_ = new SessionBrowser(context_, panels_);
  AddPanel("browser", "Session", browser_);
  cleaning_ = new CleaningPanel(context_, timeline_->tracks(), panels_);
  AddPanel("cleaning", "Cleaning", cleaning_);
  gaps_ = new GapManager(context_, panels_);
  AddPanel("gaps", "Gaps", gaps_);
  // A gap picked in the manager is the cleaning panel's range, for a preview or another edit.
  connect(gaps_, &GapManager::GapSelected, cleaning_, [this](int, qint64 first, qint64 end) { cleaning_->SetRange(first, end); });
  recording_ = new RecordingPanel(context_, panels_);
  AddPanel("recording", "Recording", recording_);
  connect(recording_, &RecordingPanel::TakeRecorded, browser_, &SessionBrowser::Reload);
  prep_ = new PrepPanel(context_, panels_);
  AddPanel("prep", "Prep && export", prep_);
  training_ = new TrainingPanel(context_, panels_);
  AddPanel("training", "Training", training_);
  // The graph pane docks under the window (resizable, can float); hidden until asked for, so the
  // window's default layout stays as it was.
  graph_ = new GraphPane(context_, this);
  graph_dock_ = new QDockWidget("Graph", this);
  graph_dock_->setObjectName("graph_dock");
  graph_dock_->setWidget(graph_);
  addDockWidget(Qt::BottomDockWidgetArea, graph_dock_);
  graph_dock_->hide();
  // A range selected on the graph is the cleaning panel's range, as a gap picked in the manager is.
  connect(graph_, &GraphPane::RangeSelected, cleaning_, [this](qint64 first, qint64 end) { cleaning_->SetRange(first, end); });
#ifdef FACECAP_HAVE_FACE_VIEW
  connect(training_, &TrainingPanel::FacesReady, face_view_, [this](const std::vector<FaceTrack>& faces) { face_view_->SetTracks(faces); });
#endif

  progress_ = new QProgressBar(this);
  progress_->setMaximumWidth(220);
  progress_->setRange(0, 100);
  progress_->hide();
  statusBar()->addPermanentWidget(progress_);
  unsaved_label_ = new QLabel(this);
  unsaved_label_->setObjectName("unsaved_status");
  unsaved_label_->setStyleSheet("color: #b03000;");
  statusBar()->addPermanentWidget(unsaved_label_);
  connect(context_, &StudioContext::Status, this, [this](const QString& message) { statusBar()->showMessage(message, 8000); });
  connect(context_, &StudioContext::SessionOpened, this, &MainWindow::ShowModified);
  connect(context_, &StudioContext::TakeClosed, this, &MainWindow::ShowModified);
  connect(context_, &StudioContext::TakeSaved, this, [this](const QString& summary) { statusBar()->showMessage(summary, 8000); });
  connect(context_->unsaved(), &UnsavedEdits::ModifiedChanged, this, &MainWindow::ShowModified);
  // Every path that would leave the open take (the browser, the File menu, the command line,
  // other sessions) comes through the context, which asks this one prompt first.
  context_->SetLeaveGuard([this](const QString& action) { return AskToSaveChanges(this, context_, action) != UnsavedChoice::kCancelled; });
  // Queued so the offer comes after the take is on screen, from the event loop.
  connect(context_->unsaved(), &UnsavedEdits::RestoreAvailable, this, [this] { OfferRestore(this, context_); }, Qt::QueuedConnection);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    progress_->hide();
    browser_->SelectTake(context_->take()->id);
    statusBar()->showMessage(QString("take %1: %2 frames at %3 Hz")
                                 .arg(QString::fromStdString(context_->take()->id))
                                 .arg(context_->take()->frames())
                                 .arg(context_->take()->rate_hz()),
                             8000);
    ShowModified();
  });
  connect(context_, &StudioContext::TakeFailed, this, [this] { progress_->hide(); });
  BuildMenus();
  ShowModified();
  InstallWheelGuard(this);  // viewer/wheel_guard.h: only focused controls take the wheel
}

void MainWindow::ShowModified() {
  const TakeData* take = context_->take();
  const UnsavedEdits* unsaved = context_->unsaved();
  const bool modified = unsaved->modified();
  QString title = "facecap-studio";
  if (context_->session()) title += " — " + QString::fromStdString(context_->session()->dir().string());
  if (take) title += " — " + QString::fromStdString(take->id);
  setWindowTitle(title + "[*]");
  setWindowModified(modified);
  const std::string modified_id = modified && take ? take->id : std::string();
  if (modified_id != browser_->model()->modified_take()) {
    browser_->model()->SetModifiedTake(modified_id);
    browser_->table()->resizeColumnToContents(TakesTableModel::kId);  // "id *" in bold stays on one line
  }
  QString line;
  if (modified) {
    line = QString("%1: %2 unsaved change%3").arg(QString::fromStdString(take->id)).arg(unsaved->unsaved_count()).arg(unsaved->unsaved_count() == 1 ? "" : "s");
    if (!unsaved->journal_problem().isEmpty()) line += " (not crash-safe: " + unsaved->journal_problem() + ")";
  }
  unsaved_label_->setText(line);
  unsaved_label_->setToolTip(modified ? unsaved->Pending().texts.join("\n") : QString());
  if (save_action_) save_action_->setEnabled(modified && take && !take->synthetic);
  if (revert_action_) revert_action_->setEnabled(take && !take->synthetic && context_->session());
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (AskToSaveChanges(this, context_, "closing the studio") == UnsavedChoice::kCancelled) {
    event->ignore();
    return;
  }
  event->accept();
}

MainWindow::~MainWindow() = default;

// Every panel sits in a scroll area: a panel's controls must not set the window's minimum size
// (the README's and the tests' 1280×800 screenshots; small laptop screens).
void MainWindow::AddPanel(const QString& name, const QString& title, QWidget* panel) {
  auto* scroll = new QScrollArea(panels_);
  scroll->setWidget(panel);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setProperty("panel_name", name);
  panels_->addTab(scroll, title);
}

bool MainWindow::ShowPanel(const QString& name) {
  for (int i = 0; i < panels_->count(); ++i)
    if (panels_->widget(i)->property("panel_name").toString() == name) {
      panels_->setCurrentIndex(i);
      return true;
    }
  return false;
}

BackgroundJob* MainWindow::ExportTake(const QString& path) {
  if (!context_->take()) return nullptr;
  auto take = std::make_shared<core::Take>(context_->take()->lab);
  const std::filesystem::path file = path.toStdString();
  auto* job = BackgroundJob::Start(this, "export take", [take, file](const JobControl&) -> std::function<void()> {
    io::WriteTake(*take, file);  // format from the extension, written atomically
    return {};
  });
  connect(job, &BackgroundJob::Finished, this, [this, path](bool ok, const QString& error) {
    if (ok) statusBar()->showMessage("exported " + path, 8000);
    else ReportError(this, "Cannot export the take", error);
  });
  return job;
}

VideoExport* MainWindow::ExportVideo(const QString& path, qint64 first, qint64 frames, bool show_selection) {
#ifndef FACECAP_HAVE_FACE_VIEW
  (void)first;
  (void)frames;
  (void)show_selection;
  ReportError(this, "Cannot export the video", path + ": the studio was built without the renderer (FACECAP_BUILD_RENDER=ON)");
  return nullptr;
#else
  VideoExportOptions options;
  options.path = path.toStdString();
  options.first = first;
  options.frames = frames;
  options.show_selection = show_selection;
  VideoExport* video = VideoExport::Start(marker_view_, context_, options);
  if (!video) return nullptr;
  progress_->setValue(0);
  progress_->show();
  statusBar()->showMessage(QString("exporting %1 frames of the 3D view to %2…").arg(video->frame_count()).arg(path));
  connect(video, &VideoExport::Progress, progress_, [this](double f) { progress_->setValue(static_cast<int>(100 * f)); });
  connect(video, &VideoExport::Finished, this, [this, path](bool ok, const QString& error) {
    progress_->hide();
    statusBar()->showMessage(ok ? "video written: " + path : "video not written: " + error, 8000);
  });
  return video;
#endif
}

void MainWindow::ChooseSession() {
  const QString dir = QFileDialog::getExistingDirectory(this, "Open session folder");
  if (!dir.isEmpty()) context_->OpenSession(dir.toStdString());
}

void MainWindow::ChooseNewSession() {
  // The dialog creates and opens the session itself on OK (and stays open on a refusal).
  NewSessionDialog dialog(context_, this);
  if (dialog.exec() == QDialog::Accepted) ShowPanel("recording");
}

void MainWindow::BuildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&New session…", QKeySequence::New, this, &MainWindow::ChooseNewSession);
  file->addAction("&Open session…", QKeySequence::Open, this, &MainWindow::ChooseSession);
  QAction* details = file->addAction("Session &details…", this, [this] {
    if (!context_->session()) return;
    SessionDetailsDialog dialog(context_, this);
    dialog.exec();
  });
  details->setEnabled(false);
  connect(context_, &StudioContext::SessionOpened, details, [details] { details->setEnabled(true); });
  file->addAction("Open marker &file…", this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Open a marker file on its own", {}, "Marker files (*.c3d *.trc *.tsv)");
    if (!path.isEmpty()) context_->OpenTakeFile(path.toStdString());
  });
#ifdef FACECAP_HAVE_FACE_VIEW
  file->addAction("Open &FAP file…", this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Play an MPEG-4 .fap file on the face", {}, "MPEG-4 FAP files (*.fap)");
    if (!path.isEmpty()) face_view_->OpenFapFile(path.toStdString());
  });
#endif
  file->addAction("&Export take markers…", this, [this] {
    if (!context_->take()) return;
    const QString path = QFileDialog::getSaveFileName(this, "Export the take's markers (as shown, with edits)",
                                                      QString::fromStdString(context_->take()->id) + ".c3d",
                                                      "Marker files (*.c3d *.trc *.tsv)");
    if (!path.isEmpty()) ExportTake(path);
  });
#ifdef FACECAP_HAVE_FACE_VIEW
  file->addAction("Export &video of the 3D view…", this, [this] {
    if (!context_->take()) return;
    QString name = QString::fromStdString(context_->take()->id);
    name.replace(':', '-');
    const QString path = QFileDialog::getSaveFileName(this, "Export a video of the 3D view with the take's sound (the whole take, real time)",
                                                      name + ".mp4", "Video (*.mp4 *.mov *.mkv)");
    if (!path.isEmpty()) ExportVideo(path, 0, -1, video_selection_action_->isChecked());
  });
  video_selection_action_ = file->addAction("Videos show the selected marker");
  video_selection_action_->setCheckable(true);
  video_selection_action_->setObjectName("video_selection_action");
#endif
  file->addSeparator();
  save_action_ = file->addAction("&Save take", QKeySequence::Save, this, [this] { SaveOpenTake(context_, this); });
  save_action_->setObjectName("save_take_action");
  revert_action_ = file->addAction("&Revert take to recorded…", this, [this] { RevertOpenTake(this, context_); });
  revert_action_->setObjectName("revert_take_action");
  file->addSeparator();
  // Through the window's close, so unsaved changes are asked about (closeEvent).
  quit_action_ = file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  connect(browser_, &SessionBrowser::OpenSessionRequested, this, &MainWindow::ChooseSession);
  connect(browser_, &SessionBrowser::NewSessionRequested, this, &MainWindow::ChooseNewSession);

  QMenu* edit = menuBar()->addMenu("&Edit");
  // Not QUndoStack::createUndoAction: undo and redo wait while a save writes the files.
  QUndoStack* stack = context_->undo_stack();
  QAction* undo = edit->addAction("&Undo", QKeySequence::Undo, context_, &StudioContext::Undo);
  QAction* redo = edit->addAction("&Redo", QKeySequence::Redo, context_, &StudioContext::Redo);
  undo->setEnabled(false);
  redo->setEnabled(false);
  connect(stack, &QUndoStack::canUndoChanged, undo, &QAction::setEnabled);
  connect(stack, &QUndoStack::canRedoChanged, redo, &QAction::setEnabled);
  connect(stack, &QUndoStack::undoTextChanged, undo, [undo](const QString& text) { undo->setText(text.isEmpty() ? "&Undo" : "&Undo " + text); });
  connect(stack, &QUndoStack::redoTextChanged, redo, [redo](const QString& text) { redo->setText(text.isEmpty() ? "&Redo" : "&Redo " + text); });
  edit->addSeparator();
  edit->addAction("Revert take to &recorded…", this, [this] { RevertOpenTake(this, context_); });

  QMenu* view = menuBar()->addMenu("&View");
  QAction* head = view->addAction("&Head frame");
  head->setCheckable(true);
  head->setShortcut(QKeySequence("H"));
  connect(head, &QAction::toggled, this,
          [this](bool on) { context_->SetCoordinates(on ? CoordinateFrame::kHead : CoordinateFrame::kLab); });
  connect(context_, &StudioContext::CoordinatesChanged, head, [this, head] {
    const QSignalBlocker block(head);
    head->setChecked(context_->coordinates() == CoordinateFrame::kHead);
  });
  view->addAction("&Reset 3D view", QKeySequence("R"), marker_view_, &MarkerView::ResetCamera);
  QAction* graph = graph_dock_->toggleViewAction();
  graph->setText("&Graph");
  graph->setShortcut(QKeySequence("G"));
  graph->setObjectName("graph_action");
  view->addAction(graph);
}

}  // namespace facecap::viewer
