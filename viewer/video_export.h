#pragma once
// Video of the 3D view: frames of the open take — a recorded take, a file or a synthesised
// utterance — rendered with the view's camera and options, written with the take's speech as an
// H.264 + AAC video (MP4, MOV or Matroska, from the name) by the renderer's render::VideoWriter, the
// one video writer of the project. The selected marker's halo is left out unless asked for: it is
// the editor's state, not the take. Rendering needs the GL context, so it runs on the UI thread one
// frame per event-loop turn (~25 ms each with software GL, so the UI stays responsive); encoding
// and writing run on a worker thread (BackgroundJob) fed through a short queue. The writer works
// under a temporary name and renames at the end, so a cancelled or failed export leaves no half
// file under the name asked for. Built where the renderer is (FACECAP_BUILD_RENDER).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include <QObject>
#include <QPointer>
#include <QSize>
#include <QString>

namespace facecap::viewer {

class BackgroundJob;
class MarkerView;
class StudioContext;
struct SpeechPcm;

struct VideoExportOptions {
  std::filesystem::path path;     // .mp4, .mov or .mkv
  std::int64_t first = 0;         // first take frame
  std::int64_t frames = -1;       // -1 = to the end of the take
  bool show_selection = false;    // draw the selected marker's halo as the view does
  bool with_audio = true;         // the take's speech, when it has any
};

// The speech under take frames [first, first + frames) at `rate_hz` (mono, ±1): silence where the
// recording does not reach. What the video's sound track holds.
std::vector<float> SpeechForFrames(const SpeechPcm& speech, std::int64_t first, std::int64_t frames, double rate_hz);

// Frames of a take at `rate_hz` shown at ≤ 240 frames per second (what the encoder takes): every
// `step`-th frame at rate_hz / step, still real time.
struct VideoPacing {
  std::int64_t step = 1;
  double fps = 0.0;
};
VideoPacing PaceForRate(double rate_hz);

class VideoExport : public QObject {
  Q_OBJECT

 public:
  // Starts exporting; nullptr after reporting an error (no take, an empty range, a name that is
  // not .mp4/.mov/.mkv).
  static VideoExport* Start(MarkerView* view, StudioContext* context, const VideoExportOptions& options);
  ~VideoExport() override;

  void Cancel();
  std::int64_t frame_count() const { return count_; }  // video frames
  QSize frame_size() const { return size_; }
  bool has_audio() const { return has_audio_; }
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
  VideoPacing pacing_;
  std::int64_t count_ = 0, next_ = 0;
  QSize size_;
  bool has_audio_ = false;
  std::shared_ptr<Queue> queue_;
  QPointer<BackgroundJob> writer_;
  bool done_ = false;
};

}  // namespace facecap::viewer
