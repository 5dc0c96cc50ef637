#include "viewer/video_export.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>

#include <QImage>
#include <QTimer>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/marker_view.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

// Rendered frames waiting for the writer; the UI pauses rendering while it holds kMaxQueued.
struct VideoExport::Queue {
  static constexpr std::size_t kMaxQueued = 6;
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<QImage> frames;
  bool closed = false;
};

VideoExport* VideoExport::Start(MarkerView* view, StudioContext* context, const VideoExportOptions& options) {
  auto fail = [](const QString& message) -> VideoExport* {
    ReportError(nullptr, "Cannot export the video", message);
    return nullptr;
  };
  const TakeData* take = context->take();
  if (!take) return fail("no take is open");
  if (options.path.extension() != ".avi") return fail(QString::fromStdString(options.path.string()) + ": the video is Motion-JPEG in an .avi file; name it *.avi");
  if (options.first < 0 || options.first >= take->frames())
    return fail(QString("first frame %1 is outside the take's %2 frames").arg(options.first).arg(take->frames()));
  auto* exporter = new VideoExport(view, context, options);
  exporter->count_ = options.frames < 0 ? take->frames() - options.first : std::min(options.frames, take->frames() - options.first);
  if (exporter->count_ < 1) {
    delete exporter;
    return fail("no frames to export");
  }
  const double fps = options.fps > 0 ? options.fps : take->rate_hz();
  // MJPG wants even sizes; the first rendered frame fixes the size for the whole video.
  const QSize widget = view->RenderFrame(options.first).size();
  exporter->size_ = QSize(widget.width() & ~1, widget.height() & ~1);
  if (exporter->size_.width() < 2 || exporter->size_.height() < 2) {
    delete exporter;
    return fail("the 3D view is not shown (no pixels to record)");
  }
  const fs::path final_path = options.path;
  const fs::path part = fs::path(final_path).replace_extension(".part.avi");
  auto queue = exporter->queue_ = std::make_shared<Queue>();
  const QSize size = exporter->size_;
  const std::int64_t count = exporter->count_;
  exporter->writer_ = BackgroundJob::Start(exporter, "video export", [=](const JobControl& control) -> std::function<void()> {
    if (final_path.has_parent_path()) fs::create_directories(final_path.parent_path());
    cv::VideoWriter writer(part.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(size.width(), size.height()));
    if (!writer.isOpened()) throw IoError("cannot open " + part.string() + " for writing (OpenCV VideoWriter, MJPG)");
    std::int64_t written = 0;
    cv::Mat bgr;
    try {
      while (true) {
        QImage image;
        {
          std::unique_lock lock(queue->mutex);
          queue->ready.wait_for(lock, std::chrono::milliseconds(100), [&] { return !queue->frames.empty() || queue->closed; });
          if (control.cancel.cancelled()) throw CancelledError();
          if (queue->frames.empty()) {
            if (queue->closed) break;
            continue;
          }
          image = std::move(queue->frames.front());
          queue->frames.pop_front();
        }
        queue->ready.notify_all();
        if (image.size() != size) image = image.scaled(size, Qt::IgnoreAspectRatio, Qt::SmoothTransformation);
        image = image.convertToFormat(QImage::Format_RGB888);
        const cv::Mat rgb(image.height(), image.width(), CV_8UC3, image.bits(), static_cast<std::size_t>(image.bytesPerLine()));
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        writer.write(bgr);
        ++written;
        control.Report("video", static_cast<double>(written) / static_cast<double>(count));
      }
      writer.release();
    } catch (...) {
      writer.release();
      std::error_code ignored;
      fs::remove(part, ignored);
      throw;
    }
    fs::rename(part, final_path);
    return {};
  });
  connect(exporter->writer_, &BackgroundJob::Progress, exporter, [exporter](const QString&, double f) { emit exporter->Progress(f); });
  connect(exporter->writer_, &BackgroundJob::Finished, exporter, [exporter](bool ok, const QString& error) {
    exporter->done_ = true;
    if (!ok && error != "cancelled") ReportError(nullptr, "Cannot export the video", error);
    emit exporter->Finished(ok, error);
    exporter->deleteLater();
  });
  // Another take replacing this one ends the export (its frames would belong to that take).
  connect(context, &StudioContext::TakeOpened, exporter, &VideoExport::Cancel);
  connect(context, &StudioContext::TakeClosed, exporter, &VideoExport::Cancel);
  QTimer::singleShot(0, exporter, &VideoExport::RenderNext);
  return exporter;
}

VideoExport::VideoExport(MarkerView* view, StudioContext* context, VideoExportOptions options)
    : QObject(view), view_(view), context_(context), options_(std::move(options)) {}

VideoExport::~VideoExport() {
  if (queue_) {
    {
      const std::lock_guard lock(queue_->mutex);
      queue_->closed = true;
    }
    queue_->ready.notify_all();
  }
  if (writer_) {
    writer_->Cancel();
    writer_->Wait();
  }
}

void VideoExport::Cancel() {
  if (writer_) writer_->Cancel();
  if (queue_) queue_->ready.notify_all();
}

void VideoExport::RenderNext() {
  if (done_ || !writer_ || writer_->cancelled() || next_ >= count_) return;
  if (!view_ || !context_->take()) {
    Cancel();
    return;
  }
  {
    std::unique_lock lock(queue_->mutex);
    if (queue_->frames.size() >= Queue::kMaxQueued) {
      lock.unlock();
      QTimer::singleShot(5, this, &VideoExport::RenderNext);  // let the writer catch up
      return;
    }
  }
  QImage image = view_->RenderFrame(options_.first + next_);
  ++next_;
  {
    const std::lock_guard lock(queue_->mutex);
    queue_->frames.push_back(std::move(image));
    queue_->closed = next_ >= count_;
  }
  queue_->ready.notify_all();
  if (next_ < count_) QTimer::singleShot(0, this, &VideoExport::RenderNext);
}

}  // namespace facecap::viewer
