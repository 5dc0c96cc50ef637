#pragma once
// Long work (opening a take, prep, recording finalisation) runs here, off the UI thread, with the
// libraries' own progress callback and cancel token (core/progress.h). The work function returns
// a continuation that runs back on the UI thread with the result, so results never cross threads
// by shared mutable state and exceptions never cross threads at all (they become Finished(false)).
#include <atomic>
#include <functional>

#include <QElapsedTimer>
#include <QObject>
#include <QString>

#include "core/progress.h"

class QThread;

namespace facecap::viewer {

class BackgroundJob : public QObject {
  Q_OBJECT

 public:
  // What runs on the worker thread; returns what then runs on the UI thread (may be empty).
  using Work = std::function<std::function<void()>(const JobControl& job)>;

  // Starts `work` now. The job deletes itself after Finished; `parent` owning it stops it (cancel
  // and wait) when the parent goes first.
  static BackgroundJob* Start(QObject* parent, const QString& name, Work work);
  ~BackgroundJob() override;

  void Cancel() { cancel_.Cancel(); }
  bool cancelled() const { return cancel_.cancelled(); }
  const QString& name() const { return name_; }
  // Blocks the caller until the worker ends (tests; the destructor).
  void Wait();

 signals:
  // At most every 50 ms, on the UI thread.
  void Progress(const QString& stage, double fraction);
  // After the continuation ran; `error` empty on success, "cancelled" when cancelled.
  void Finished(bool ok, const QString& error);

 private:
  BackgroundJob(QObject* parent, QString name) : QObject(parent), name_(std::move(name)) {}
  void Deliver(bool ok, const QString& error, std::function<void()> then);

  QString name_;
  CancelToken cancel_;
  QThread* thread_ = nullptr;
  std::atomic<qint64> last_progress_ms_{-1000};
  QElapsedTimer clock_;
};

}  // namespace facecap::viewer
