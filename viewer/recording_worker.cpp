#include "viewer/recording_worker.h"

namespace facecap::viewer {

RecordingWorker::RecordingWorker(QObject* parent) : QObject(parent) { qRegisterMetaType<LiveStatus>(); }

RecordingWorker::~RecordingWorker() { Disconnect(); }

void RecordingWorker::Connect(const std::string& url, const std::filesystem::path& session_dir,
                              const std::string& audio_url, const acq::AudioSourceOptions& audio) {
  Disconnect();
  acq::RecordingOptions options;
  options.source_url = url;
  options.audio_url = audio_url;
  options.audio = audio;
  audio_rate_hz_ = audio.rate_hz;
  // Every callback runs on the recording thread; signals emitted there reach the UI queued.
  acq::RecordingCallbacks callbacks;
  callbacks.streaming = [this](const acq::StreamDescription& description) {
    QStringList names;
    for (const auto& n : description.marker_names) names << QString::fromStdString(n);
    emit Streaming(names, description.rate_hz);
  };
  callbacks.frame = [this](const acq::Frame& frame) {
    const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::steady_clock::now().time_since_epoch()).count();
    if (now - last_live_ns_.load() < 33'000'000) return;
    last_live_ns_ = now;
    emit Live(QVector<float>(frame.positions.begin(), frame.positions.end()));
  };
  callbacks.status = [this](const acq::RecordingStatus& status) {
    LiveStatus live;
    live.state = acq::ToString(status.markers.state);
    live.message = QString::fromStdString(status.markers.message);
    live.rate_hz = status.markers.rate_hz;
    live.received = status.markers.frames_received;
    live.dropped = status.markers.frames_dropped;
    live.latency_ms = status.markers.latency_ms;
    live.recording = status.recording;
    live.take_frames = status.take_frames;
    if (status.audio) {
      live.has_audio = true;
      live.audio_state = acq::ToString(status.audio->state);
      live.audio_message = QString::fromStdString(status.audio->message);
      live.take_audio_s = static_cast<double>(status.take_audio_samples) / audio_rate_hz_;
    }
    emit StatusChanged(live);
  };
  callbacks.take_started = [this](const std::string& id) { emit TakeStarted(QString::fromStdString(id)); };
  callbacks.take_finished = [this](const acq::TakeSummary& summary) {
    QStringList warnings;
    for (const auto& w : summary.warnings) warnings << QString::fromStdString(w);
    emit TakeFinished(QString::fromStdString(summary.take_id), summary.rows, summary.dropped_frames, summary.duration_s,
                      warnings);
  };
  callbacks.take_failed = [this](const std::string& id, const std::string& error) {
    emit TakeFailed(QString::fromStdString(id), QString::fromStdString(error));
  };
  session_ = std::make_unique<acq::RecordingSession>(session_dir, std::move(options), std::move(callbacks));  // throws
  session_->Start();
}

void RecordingWorker::Disconnect() {
  if (!session_) return;
  session_->Stop();  // finishes a running take
  session_.reset();
  LiveStatus live;
  live.state = "disconnected";
  emit StatusChanged(live);
}

void RecordingWorker::StartTake(const acq::TakeInfo& info, bool drive_capture) {
  if (!session_) return;
  acq::TakeRequest request;
  request.info = info;
  request.drive_capture = drive_capture;
  session_->StartTake(std::move(request));
}

void RecordingWorker::StopTake() {
  if (session_) session_->StopTake();
}

}  // namespace facecap::viewer
