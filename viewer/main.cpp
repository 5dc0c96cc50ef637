// facecap-studio [SESSION|FILE] [--take ID] [--frame N] [--panel NAME] [--screenshot FILE]
// With --screenshot: opens that state, renders, writes a PNG of the whole window and exits (0 on
// success, 1 when the session or take could not be opened or the file not written; errors go to
// stderr instead of dialogs).
#include <QApplication>
#include <QEventLoop>
#include <QTimer>

#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_view.h"
#include "viewer/screenshot.h"
#include "viewer/studio_context.h"
#include "viewer/studio_options.h"
#include "viewer/vtk_gl_widget.h"

using namespace facecap::viewer;

namespace {

// Opens what the options name; in screenshot mode waits for the take to load. False on failure.
bool OpenState(MainWindow& window, const StudioOptions& options, bool wait) {
  StudioContext* context = window.context();
  if (!options.session.isEmpty() && !context->OpenSession(options.session.toStdString())) return false;
  if (!options.panel.isEmpty()) window.ShowPanel(options.panel);
  SceneOptions scene = window.marker_view()->options();
  scene.labels = options.labels;
  window.marker_view()->SetOptions(scene);
  if (options.head_frame) context->SetCoordinates(CoordinateFrame::kHead);
  if (options.take.isEmpty() && options.file.isEmpty()) return true;
  if (options.file.isEmpty() && !context->session()->catalog().FindTake(options.take.toStdString())) {
    ReportError(&window, "Cannot open take",
                QString("take %1 is not in the session's catalog (%2)")
                    .arg(options.take, QString::fromStdString(context->session()->catalog().path().string())));
    return false;
  }
  BackgroundJob* job = options.file.isEmpty() ? context->OpenTake(options.take.toStdString())
                                              : context->OpenTakeFile(options.file.toStdString());
  const qint64 frame = options.frame.value_or(0);
  const std::string marker = options.marker.toStdString();
  QObject::connect(context, &StudioContext::TakeOpened, context, [context, frame, marker] {
    context->SetFrame(frame);
    if (marker.empty()) return;
    const int m = context->take()->lab.FindMarker(marker);
    if (m < 0)
      ReportError(nullptr, "Cannot select marker", QString("take %1 has no marker %2")
                                                       .arg(QString::fromStdString(context->take()->id), QString::fromStdString(marker)));
    context->SelectMarker(m);
  }, Qt::SingleShotConnection);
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

}  // namespace

int main(int argc, char** argv) {
  SetDefaultSurfaceFormat();  // before QApplication (VTK needs a 3.2 core context)
  QApplication app(argc, argv);
  QApplication::setApplicationName("facecap-studio");
  QApplication::setApplicationVersion(FACECAP_VERSION);
  int exit_code = 0;
  const std::optional<StudioOptions> options = ParseStudioOptions(QApplication::arguments(), &exit_code);
  if (!options) return exit_code;
  const bool screenshot = !options->screenshot.isEmpty();
  SetHeadlessErrors(screenshot);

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
    if (!SaveScreenshot(&window, options->screenshot)) return 1;
    return TakeRecentErrors().isEmpty() ? 0 : 1;
  }
  QTimer::singleShot(0, &window, [&window, &options] { OpenState(window, *options, false); });
  return app.exec();
}
