#include "viewer/background_job.h"

#include <QPointer>
#include <QThread>

#ifdef __linux__
#include <sys/resource.h>
#include <unistd.h>
#endif

#include "core/error.h"
#include "viewer/error_report.h"

namespace facecap::viewer {
namespace {

// Jobs yield the CPU to the UI thread (and to Mesa's render threads) when both want it: on two
// cores a training or prep job at the UI's priority stalled the UI for 100+ ms at a time. Nice 10
// gives the job about a tenth of a contended core and all of an idle one. (QThread's priorities
// are no-ops for SCHED_OTHER on Linux; IdlePriority would starve the job behind playback.)
// Threads the job starts inherit it, the shared worker pool's included when a job creates it.
void LowerThisThreadsPriority() {
#ifdef __linux__
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
#endif
}

}  // namespace

BackgroundJob* BackgroundJob::Start(QObject* parent, const QString& name, Work work) {
  auto* job = new BackgroundJob(parent, name);
  job->clock_.start();
  JobControl control;
  control.cancel = job->cancel_;
  QPointer<BackgroundJob> self(job);
  control.progress = [job, self](const ProgressEvent& event) {
    // Throttled: a stage reporting per frame must not flood the UI thread's event queue.
    const qint64 now = job->clock_.elapsed();
    if (now - job->last_progress_ms_.load() < 50 && event.fraction < 1.0) return;
    job->last_progress_ms_ = now;
    const QString stage = QString::fromUtf8(event.stage.data(), static_cast<int>(event.stage.size()));
    const double fraction = event.fraction;
    QMetaObject::invokeMethod(job, [self, stage, fraction] {
      if (self) emit self->Progress(stage, fraction);
    }, Qt::QueuedConnection);
  };
  job->thread_ = QThread::create([job, self, control, work = std::move(work), name] {
    LowerThisThreadsPriority();
    std::function<void()> then;
    bool ok = true;
    QString error;
    try {
      then = work(control);
    } catch (const CancelledError&) {
      ok = false;
      error = QStringLiteral("cancelled");
    } catch (...) {
      ok = false;
      error = DescribeCurrentException(name);
    }
    QMetaObject::invokeMethod(job, [self, ok, error, then = std::move(then)]() mutable {
      if (self) self->Deliver(ok, error, std::move(then));
    }, Qt::QueuedConnection);
  });
  job->thread_->start();
  return job;
}

void BackgroundJob::Deliver(bool ok, const QString& error, std::function<void()> then) {
  Wait();
  if (ok && then) {
    try {
      then();
    } catch (...) {
      ok = false;
      const QString message = DescribeCurrentException(name_);
      emit Finished(false, message);
      deleteLater();
      return;
    }
  }
  emit Finished(ok, error);
  deleteLater();
}

void BackgroundJob::Wait() {
  if (thread_) {
    thread_->wait();
    delete thread_;
    thread_ = nullptr;
  }
}

BackgroundJob::~BackgroundJob() {
  cancel_.Cancel();
  Wait();
}

}  // namespace facecap::viewer
