#include "viewer/video_export.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>

#include <QImage>
#include <QTimer>

#include "core/error.h"
#include "render/video_writer.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/marker_view.h"
#include "viewer/studio_context.h"
#include "viewer/waveform.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

constexpr double kMaxFps = 240.0;  // render::VideoOptions' upper bound

render::RgbImage ToRgb(QImage image, const QSize& size) {
  if (image.size() != size) image = image.scaled(size, Qt::IgnoreAspectRatio, Qt::SmoothTransformation);
  image = image.convertToFormat(QImage::Format_RGB888);
  render::RgbImage rgb(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y)
    std::copy_n(image.constScanLine(y), 3 * static_cast<std::size_t>(image.width()), rgb.Pixel(0, y));
  return rgb;
}

}  // namespace

std::vector<float> SpeechForFrames(const SpeechPcm& speech, std::int64_t first, std::int64_t frames, double rate_hz) {
  if (speech.rate_hz <= 0 || rate_hz <= 0 || frames <= 0) return {};
  const double start_s = static_cast<double>(first) / rate_hz;
  const auto count = static_cast<std::int64_t>(std::llround(static_cast<double>(frames) / rate_hz * speech.rate_hz));
  const auto offset = static_cast<std::int64_t>(std::llround((start_s - speech.start_s) * speech.rate_hz));
  std::vector<float> out(static_cast<std::size_t>(count), 0.0f);
  const auto available = static_cast<std::int64_t>(speech.samples.size());
  for (std::int64_t i = std::max<std::int64_t>(0, -offset); i < count && offset + i < available; ++i)
    out[static_cast<std::size_t>(i)] = static_cast<float>(speech.samples[static_cast<std::size_t>(offset + i)]) / 32768.0f;
  return out;
}

VideoPacing PaceForRate(double rate_hz) {
  VideoPacing pacing;
  pacing.step = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(rate_hz / kMaxFps - 1e-9)));
  pacing.fps = rate_hz / static_cast<double>(pacing.step);
  return pacing;
}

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
  if (!render::IsVideoPath(options.path))
    return fail(QString::fromStdString(options.path.string()) +
                ": the video is H.264 with the take's sound; name it *.mp4, *.mov or *.mkv");
  if (options.first < 0 || options.first >= take->frames())
    return fail(QString("first frame %1 is outside the take's %2 frames").arg(options.first).arg(take->frames()));
  if (take->rate_hz() <= 0) return fail("the take has no frame rate");
  auto* exporter = new VideoExport(view, context, options);
  const std::int64_t take_frames =
      options.frames < 0 ? take->frames() - options.first : std::min(options.frames, take->frames() - options.first);
  exporter->pacing_ = PaceForRate(take->rate_hz());
  exporter->count_ = (take_frames + exporter->pacing_.step - 1) / exporter->pacing_.step;
  if (exporter->count_ < 1) {
    delete exporter;
    return fail("no frames to export");
  }
  // 4:2:0 video wants even sizes; the first rendered frame fixes the size for the whole video.
  const QSize widget = view->RenderFrame(options.first, options.show_selection).size();
  exporter->size_ = QSize(std::min(widget.width() & ~1, 8192), std::min(widget.height() & ~1, 8192));
  if (exporter->size_.width() < 16 || exporter->size_.height() < 16) {
    delete exporter;
    return fail("the 3D view is not shown (no pixels to record)");
  }
  render::VideoOptions video;
  video.width = exporter->size_.width();
  video.height = exporter->size_.height();
  video.fps = exporter->pacing_.fps;
  const TakeAudio* audio = context->audio();
  if (options.with_audio && audio && audio->speech && audio->speech->rate_hz >= 8000 && audio->speech->rate_hz <= 192000) {
    video.audio = SpeechForFrames(*audio->speech, options.first, take_frames, take->rate_hz());
    video.audio_rate_hz = audio->speech->rate_hz;
    exporter->has_audio_ = !video.audio.empty();
  }
  auto queue = exporter->queue_ = std::make_shared<Queue>();
  const QSize size = exporter->size_;
  const std::int64_t count = exporter->count_;
  const fs::path path = options.path;
  exporter->writer_ = BackgroundJob::Start(exporter, "video export", [=](const JobControl& control) -> std::function<void()> {
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    render::VideoWriter writer(path, video);  // without Finish(), its temporary file is removed
    std::int64_t written = 0;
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
      writer.Write(ToRgb(std::move(image), size));
      ++written;
      control.Report("video", static_cast<double>(written) / static_cast<double>(count));
    }
    writer.Finish();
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
  QImage image = view_->RenderFrame(options_.first + next_ * pacing_.step, options_.show_selection);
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
