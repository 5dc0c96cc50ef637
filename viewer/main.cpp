// facecap-studio [SESSION|FILE] [--take ID] [--frame N] [--panel NAME] [--screenshot FILE] [--edit OP]...
//                [--view T0:T1] [--selection T0:T1]
// With --screenshot: opens that state, renders, writes a PNG of the whole window and exits (0 on
// success, 1 when the session or take could not be opened or the file not written; errors go to
// stderr instead of dialogs). With --edit: makes those edits once the take (and its head frame)
// is shown and prints one line per edit to stdout, the last when every edit is in the crash
// journal ("edits journalled: N records in <file>"); errors go to stderr, the prompts about
// unsaved changes stay (the studio runs on with the edits unsaved).
#include <cstdio>
#include <cstring>

#include <QApplication>
#include <QDockWidget>
#include <QEventLoop>
#include <QTimer>

#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/graph_pane.h"
#include "viewer/main_window.h"
#include "viewer/marker_view.h"
#include "viewer/screenshot.h"
#include "viewer/scripted_edits.h"
#include "viewer/unsaved_edits.h"
#include "viewer/unsaved_prompt.h"
#include "viewer/studio_context.h"
#include "viewer/studio_options.h"
#include "viewer/vtk_gl_widget.h"

using namespace facecap::viewer;

namespace {

void ApplyEdits(MainWindow& window, const QStringList& edits) {
  for (const QString& op : edits) {
    const QString problem = ApplyScriptedEdit(window, op);
    std::printf("edit %s: %s\n", qUtf8Printable(op), problem.isEmpty() ? "done" : qUtf8Printable(problem));
    std::fflush(stdout);
  }
  const UnsavedEdits* unsaved = window.context()->unsaved();
  if (unsaved->journal_open())
    std::printf("edits journalled: %llu records in %s (last append %.2f ms)\n",
                static_cast<unsigned long long>(unsaved->journal_records()),
                unsaved->journal_path().c_str(), unsaved->last_append_ms());
  else
    std::printf("edits not journalled: %s\n", qUtf8Printable(unsaved->journal_problem()));
  std::fflush(stdout);
}

// Opens what the options name; in screenshot mode waits for the take to load. False on failure.
bool OpenState(MainWindow& window, const StudioOptions& options, bool wait) {
  StudioContext* context = window.context();
  if (!options.session.isEmpty() && !context->OpenSession(options.session.toStdString())) return false;
  if (!options.panel.isEmpty()) window.ShowPanel(options.panel);
  SceneOptions scene = window.marker_view()->options();
  scene.labels = options.labels;
  window.marker_view()->SetOptions(scene);
  if (options.head_frame) context->SetCoordinates(CoordinateFrame::kHead);
  if (options.graph) window.graph_dock()->show();
  if (options.take.isEmpty() && options.file.isEmpty()) return true;
  if (options.file.isEmpty() && !context->session()->catalog().FindTake(options.take.toStdString())) {
    ReportError(&window, "Cannot open take",
                QString("take %1 is not in the session's catalog (%2)")
                    .arg(options.take, QString::fromStdString(context->session()->catalog().path().string())));
    return false;
  }
  BackgroundJob* job = options.file.isEmpty() ? context->OpenTake(options.take.toStdString())
                                              : context->OpenTakeFile(options.file.toStdString());
  if (!job) return false;
  const qint64 frame = options.frame.value_or(0);
  const std::string marker = options.marker.toStdString();
  if (!options.edits.isEmpty()) {
    const QStringList edits = options.edits;
    QObject::connect(context, &StudioContext::TakeOpened, &window, [&window, edits] {
      // From the event loop (the load has ended and the head frame job has started), after the
      // head frame (a trim waits for it).
      QTimer::singleShot(0, &window, [&window, edits] {
        auto apply = [&window, edits] { ApplyEdits(window, edits); };
        if (window.context()->head_pending())
          QObject::connect(window.context(), &StudioContext::HeadFrameReady, &window, apply, Qt::SingleShotConnection);
        else
          apply();
      });
    }, Qt::SingleShotConnection);
  }
  QObject::connect(context, &StudioContext::TakeOpened, context, [context, frame, marker, view = options.view,
                                                                   selection = options.selection] {
    context->SetFrame(frame);
    if (view) context->SetViewRange(view->first, view->second);
    if (selection) context->SetTimeSelection(selection->first, selection->second);
    if (marker.empty()) return;
    const int m = context->take()->lab.FindMarker(marker);
    if (m < 0)
      ReportError(nullptr, "Cannot select marker", QString("take %1 has no marker %2")
                                                       .arg(QString::fromStdString(context->take()->id), QString::fromStdString(marker)));
    context->SelectMarker(m);
  }, Qt::SingleShotConnection);
  if (!options.graph_markers.isEmpty()) {
    const QStringList graph_markers = options.graph_markers;
    QObject::connect(context, &StudioContext::TakeOpened, &window, [&window, graph_markers] {
      for (const QString& name : graph_markers)
        if (!window.graph()->AddMarker(name))
          ReportError(nullptr, "Cannot plot marker", QString("take %1 has no marker %2").arg(QString::fromStdString(window.context()->take()->id), name));
    }, Qt::SingleShotConnection);
  }
  if (!wait) return true;
  bool ok = false;
  QEventLoop loop;
  QObject::connect(job, &BackgroundJob::Finished, &loop, [&](bool success, const QString&) {
    ok = success;
    loop.quit();
  });
  loop.exec();
  if (ok && context->head_pending()) {
    QEventLoop head;
    QObject::connect(context, &StudioContext::HeadFrameReady, &head, &QEventLoop::quit);
    QTimer::singleShot(30000, &head, &QEventLoop::quit);
    head.exec();
  }
  return ok;
}

// --help, --version and their short forms: answered without a display.
bool AsksForHelp(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    for (const char* flag : {"-h", "--help", "-?", "--help-all", "-v", "--version"})
      if (std::strcmp(argv[i], flag) == 0) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  int exit_code = 0;
  if (AsksForHelp(argc, argv)) {
    // A QApplication needs a display (without one the platform plugin aborts); help does not.
    QCoreApplication core(argc, argv);
    QCoreApplication::setApplicationName("facecap-studio");
    QCoreApplication::setApplicationVersion(FACECAP_VERSION);
    if (!ParseStudioOptions(QCoreApplication::arguments(), &exit_code)) return exit_code;
  }
  SetDefaultSurfaceFormat();  // before QApplication (VTK needs a 3.2 core context)
  QApplication app(argc, argv);
  QApplication::setApplicationName("facecap-studio");
  QApplication::setApplicationVersion(FACECAP_VERSION);
  const std::optional<StudioOptions> options = ParseStudioOptions(QApplication::arguments(), &exit_code);
  if (!options) return exit_code;
  const bool screenshot = !options->screenshot.isEmpty();
  // Scripted runs (--screenshot, --edit) report errors on stderr: nobody is there to close a dialog.
  SetHeadlessErrors(screenshot || !options->edits.isEmpty());
  SetInteractivePrompts(!screenshot);

  MainWindow window;
  window.resize(options->width, options->height);
  window.show();
  if (screenshot) {
    if (!OpenState(window, *options, true)) return 1;
    // Two turns of the event loop: layouts settle and the GL widget initialises and paints.
    for (int i = 0; i < 3; ++i) {
      QApplication::processEvents();
      QEventLoop pause;
      QTimer::singleShot(50, &pause, &QEventLoop::quit);
      pause.exec();
    }
    // A failure reported meanwhile (an unknown --marker, a layout that did not load) leaves no
    // file: a PNG on disk means the state asked for is what it shows.
    if (!TakeRecentErrors().isEmpty()) return 1;
    if (!SaveScreenshot(&window, options->screenshot)) return 1;
    return 0;
  }
  QTimer::singleShot(0, &window, [&window, &options] { OpenState(window, *options, false); });
  return app.exec();
}
