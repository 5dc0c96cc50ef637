#pragma once
// The recording loop off the UI thread: one thread pulls frames from a MarkerSource (OpenSource:
// qtm://, replay://, usb://), feeds the crash-safe TakeRecorder while a take runs, forwards tracker
// events, and reports live frames (at most 30 per second) and the source's status (4 per second)
// as queued signals. The UI only posts requests (start, stop) that the loop picks up, so a slow
// disk or a vanished tracker never blocks the window. Finish() (markers.c3d, take.json, catalog
// row) runs on this thread too.
#include <atomic>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <QObject>
#include <QString>
#include <QStringList>
#include <QVector>

#include "acquisition/marker_source.h"
#include "acquisition/recorder/recorder.h"

namespace facecap::viewer {

struct LiveStatus {
  QString state;     // acq::ToString(SourceState)
  QString message;
  double rate_hz = 0.0;
  quint64 received = 0, dropped = 0;
  double latency_ms = 0.0;
  bool recording = false;
  quint64 take_frames = 0;
};

class RecordingWorker : public QObject {
  Q_OBJECT

 public:
  explicit RecordingWorker(QObject* parent = nullptr);
  ~RecordingWorker() override;  // Disconnect(): a running take is finished first

  // Opens `url` and starts the loop; takes go into `session_dir`. Throws OptionsError for a bad
  // URL (before any thread starts). Network trouble arrives later as status.
  void Connect(const std::string& url, const std::filesystem::path& session_dir);
  void Disconnect();
  bool connected() const { return thread_.joinable(); }
  bool recording() const { return recording_.load(); }

  // Requests for the loop (thread-safe; answered by TakeStarted/TakeFinished/TakeFailed).
  // `drive_capture`: the source is the master's tracker (QTM master mode): the loop calls its
  // StartCapture() before the take begins (a refusal is TakeFailed and nothing is recorded) and
  // StopCapture() when it stops. Those commands wait for QTM's replies, which is why they run here.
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
  void Loop(std::unique_ptr<acq::MarkerSource> source, std::filesystem::path session_dir);
  void FinishTake(acq::TakeRecorder& recorder, const std::string& take_id);
  // Ends a take: a driven capture is stopped first and the frames it had already sent are
  // drained into the take, then the take is finished.
  void EndTake(acq::MarkerSource& source, acq::TakeRecorder& recorder, const std::string& take_id);
  // The tracker's reason for refusing a capture command (QtmClient), or a generic one.
  static std::string CaptureError(const acq::MarkerSource& source);

  std::thread thread_;
  std::atomic<bool> stop_{false}, recording_{false};
  std::mutex mutex_;  // guards the requests
  std::optional<acq::TakeInfo> start_request_;
  bool drive_request_ = false;
  bool stop_request_ = false;
  bool driving_ = false;  // loop thread only: the running take's capture was started by us
};

}  // namespace facecap::viewer

Q_DECLARE_METATYPE(facecap::viewer::LiveStatus)
