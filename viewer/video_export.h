#pragma once
// Video of the 3D view (issue 7's export): frames of the open take — a recorded take, a file or a
// synthesised utterance — rendered with the view's camera and options, written as Motion-JPEG in
// an .avi by OpenCV's cv::VideoWriter. Rendering needs the GL context, so it runs on the UI thread
// one frame per event-loop turn (~25 ms each with software GL, so the UI stays responsive); the
// JPEG encoding and writing run on a worker thread (BackgroundJob) fed through a short queue. The
// file is written as <name>.part.avi and renamed when complete, so a cancelled or failed export
// leaves no half file under the name asked for.
#include <cstdint>
#include <filesystem>
#include <memory>

#include <QObject>
#include <QPointer>
#include <QSize>
#include <QString>

namespace facecap::viewer {

class BackgroundJob;
class MarkerView;
class StudioContext;

struct VideoExportOptions {
  std::filesystem::path path;     // .avi
  std::int64_t first = 0;         // first take frame
  std::int64_t frames = -1;       // -1 = to the end of the take
  double fps = 0.0;               // 0 = the take's rate (real time)
};

class VideoExport : public QObject {
  Q_OBJECT

 public:
  // Starts exporting; nullptr after reporting an error (no take, an empty range, not .avi).
  static VideoExport* Start(MarkerView* view, StudioContext* context, const VideoExportOptions& options);
  ~VideoExport() override;

  void Cancel();
  std::int64_t frame_count() const { return count_; }
  QSize frame_size() const { return size_; }
  const std::filesystem::path& path() const { return options_.path; }

 signals:
  void Progress(double fraction);  // frames written / frames
  // After the writer closed the file; `error` "cancelled" when cancelled.
  void Finished(bool ok, const QString& error);

 private:
  struct Queue;
  VideoExport(MarkerView* view, StudioContext* context, VideoExportOptions options);
  void RenderNext();

  QPointer<MarkerView> view_;
  StudioContext* context_;
  VideoExportOptions options_;
  std::int64_t count_ = 0, next_ = 0;
  QSize size_;
  std::shared_ptr<Queue> queue_;
  QPointer<BackgroundJob> writer_;
  bool done_ = false;
};

}  // namespace facecap::viewer
