#pragma once
// The studio's side of the recording workflow (acq::RecordingSession, the one `facecap record`
// runs too): it owns the session's recording thread and turns what that thread reports into
// queued Qt signals — live frames (at most 30 per second), the source's status (4 per second),
// takes started, finished and failed. The UI only posts requests (start, stop), so a slow disk or
// a vanished tracker never blocks the window.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <QObject>
#include <QString>
#include <QStringList>
#include <QVector>

#include "acquisition/recorder/recording_session.h"

namespace facecap::viewer {

struct LiveStatus {
  QString state;     // acq::ToString(SourceState)
  QString message;
  double rate_hz = 0.0;
  quint64 received = 0, dropped = 0;
  double latency_ms = 0.0;
  bool recording = false;
  quint64 take_frames = 0;
  // The audio input beside the tracker, when one is recording.
  bool has_audio = false;
  QString audio_state, audio_message;
  double take_audio_s = 0.0;
};

class RecordingWorker : public QObject {
  Q_OBJECT

 public:
  explicit RecordingWorker(QObject* parent = nullptr);
  ~RecordingWorker() override;  // Disconnect(): a running take is finished first

  // Opens `url` (and the audio input `audio_url` with `audio`, when not empty) and starts the
  // loop; takes go into `session_dir`. Throws OptionsError for a bad URL (before any thread
  // starts). Network and sound-server trouble arrives later as status.
  void Connect(const std::string& url, const std::filesystem::path& session_dir, const std::string& audio_url = {},
               const acq::AudioSourceOptions& audio = {});
  void Disconnect();
  bool connected() const { return session_ != nullptr; }
  bool recording() const { return session_ && session_->recording(); }

  // Requests for the loop (answered by TakeStarted/TakeFinished/TakeFailed). `drive_capture`: the
  // source is the master's tracker (QTM master mode): its StartCapture() comes before the take
  // begins (a refusal is TakeFailed and nothing is recorded), StopCapture() when it stops.
  void StartTake(const acq::TakeInfo& info, bool drive_capture = false);
  void StopTake();

 signals:
  void Streaming(const QStringList& marker_names, double rate_hz);
  void Live(const QVector<float>& positions);
  void StatusChanged(const facecap::viewer::LiveStatus& status);
  void TakeStarted(const QString& take_id);
  void TakeFinished(const QString& take_id, qint64 rows, qint64 dropped, double duration_s, const QStringList& warnings);
  void TakeFailed(const QString& take_id, const QString& error);

 private:
  std::unique_ptr<acq::RecordingSession> session_;
  std::atomic<std::int64_t> last_live_ns_{0};  // recording thread: live frames are throttled
  double audio_rate_hz_ = 48000.0;
};

}  // namespace facecap::viewer

Q_DECLARE_METATYPE(facecap::viewer::LiveStatus)
