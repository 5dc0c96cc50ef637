#include "viewer/recording_worker.h"

#include <chrono>

#include "acquisition/qtm/qtm_client.h"
#include "core/error.h"

namespace facecap::viewer {

using Clock = std::chrono::steady_clock;

RecordingWorker::RecordingWorker(QObject* parent) : QObject(parent) { qRegisterMetaType<LiveStatus>(); }

RecordingWorker::~RecordingWorker() { Disconnect(); }

void RecordingWorker::Connect(const std::string& url, const std::filesystem::path& session_dir) {
  Disconnect();
  std::unique_ptr<acq::MarkerSource> source = acq::OpenSource(url);  // throws for a bad URL
  stop_ = false;
  {
    std::lock_guard lock(mutex_);
    start_request_.reset();
    stop_request_ = false;
  }
  thread_ = std::thread(&RecordingWorker::Loop, this, std::move(source), session_dir);
}

void RecordingWorker::Disconnect() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
}

void RecordingWorker::StartTake(const acq::TakeInfo& info, bool drive_capture) {
  std::lock_guard lock(mutex_);
  start_request_ = info;
  drive_request_ = drive_capture;
  stop_request_ = false;
}

void RecordingWorker::StopTake() {
  std::lock_guard lock(mutex_);
  stop_request_ = true;
}

void RecordingWorker::FinishTake(acq::TakeRecorder& recorder, const std::string& take_id) {
  recording_ = false;
  try {
    const acq::TakeSummary summary = recorder.Finish();
    QStringList warnings;
    for (const auto& w : summary.warnings) warnings << QString::fromStdString(w);
    emit TakeFinished(QString::fromStdString(summary.take_id), summary.rows, summary.dropped_frames, summary.duration_s, warnings);
  } catch (const std::exception& error) {
    emit TakeFailed(QString::fromStdString(take_id),
                    QString::fromUtf8(error.what()) + " — the journal is kept; `facecap recover` or reopening the "
                                                      "session finishes it");
  }
}

std::string RecordingWorker::CaptureError(const acq::MarkerSource& source) {
  if (const auto* qtm = dynamic_cast<const acq::qtm::QtmClient*>(&source))
    if (std::string reason = qtm->last_command_error(); !reason.empty()) return reason;
  return "the source does not take capture commands";
}

void RecordingWorker::EndTake(acq::MarkerSource& source, acq::TakeRecorder& recorder, const std::string& take_id) {
  if (driving_) {
    driving_ = false;
    if (!source.StopCapture())
      emit TakeFailed(QString::fromStdString(take_id),
                      "the tracker did not stop the capture (" + QString::fromStdString(CaptureError(source)) +
                          "); the take ends here, the tracker may still be capturing");
    // What the tracker sent up to its stop is part of the take.
    while (std::optional<acq::Frame> frame = source.NextFrame(std::chrono::milliseconds(0))) {
      try {
        recorder.Add(*frame);
      } catch (const std::exception&) {
        break;  // the journal failure is reported by Finish()
      }
    }
  }
  FinishTake(recorder, take_id);
}

void RecordingWorker::Loop(std::unique_ptr<acq::MarkerSource> source, std::filesystem::path session_dir) {
  source->Start();
  acq::TakeRecorder recorder;
  std::string take_id;
  bool streaming_announced = false;
  auto last_live = Clock::now() - std::chrono::seconds(1), last_status = last_live;
  while (!stop_) {
    std::optional<acq::Frame> frame = source->NextFrame(std::chrono::milliseconds(20));
    const acq::SourceStatus status = source->status();
    if (!streaming_announced && (status.state == acq::SourceState::kStreaming || frame)) {
      const acq::StreamDescription description = source->description();
      if (description.rate_hz > 0) {
        QStringList names;
        for (const auto& n : description.marker_names) names << QString::fromStdString(n);
        emit Streaming(names, description.rate_hz);
        streaming_announced = true;
      }
    }
    std::optional<acq::TakeInfo> start;
    bool stop = false, drive = false;
    {
      std::lock_guard lock(mutex_);
      start.swap(start_request_);
      std::swap(stop, stop_request_);
      drive = drive_request_;
    }
    auto record = [&](const acq::Frame& f) {
      try {
        recorder.Add(f);
      } catch (const std::exception& error) {
        // The journal holds every complete record; finishing turns it into a take now.
        emit TakeFailed(QString::fromStdString(take_id), QString::fromUtf8(error.what()));
        EndTake(*source, recorder, take_id);
      }
    };
    // A frame that arrived before a stop (or retake) request belongs to the running take; without
    // this, a driven stop would drain the frames after it into the take but leave it out.
    bool frame_recorded = false;
    if (frame && (stop || start) && recorder.recording()) {
      record(*frame);
      frame_recorded = true;
    }
    if (stop && recorder.recording()) EndTake(*source, recorder, take_id);
    if (start) {
      if (recorder.recording()) EndTake(*source, recorder, take_id);  // retake: close the running take first
      try {
        const acq::StreamDescription description = source->description();
        if (!(description.rate_hz > 0)) throw Error("the source is not streaming yet (" + status.message + ")");
        if (drive) {
          if (!source->StartCapture())
            throw Error("the tracker refused to start a capture (TakeControl, New, Start): " + CaptureError(*source) +
                        ". Is another client master, or a measurement already running? Nothing was recorded.");
          driving_ = true;
        }
        recorder.Begin(session_dir, *start, description);
        take_id = start->take_id;
        recording_ = true;
        emit TakeStarted(QString::fromStdString(take_id));
      } catch (const std::exception& error) {
        if (driving_) {
          // The capture we started has no take to go into (e.g. the take folder exists): stop it.
          driving_ = false;
          source->StopCapture();
        }
        emit TakeFailed(QString::fromStdString(start->take_id), QString::fromUtf8(error.what()));
      }
    }
    if (frame) {
      if (recorder.recording() && !frame_recorded) record(*frame);
      if (Clock::now() - last_live > std::chrono::milliseconds(33)) {
        last_live = Clock::now();
        emit Live(QVector<float>(frame->positions.begin(), frame->positions.end()));
      }
    }
    for (const auto& event : source->TakeEvents())
      if (recorder.recording()) {
        try {
          recorder.AddEvent(event);
        } catch (const std::exception&) {
          // Add() reports the same journal failure on the next frame.
        }
      }
    if (Clock::now() - last_status > std::chrono::milliseconds(250)) {
      last_status = Clock::now();
      LiveStatus live;
      live.state = acq::ToString(status.state);
      live.message = QString::fromStdString(status.message);
      live.rate_hz = status.rate_hz;
      live.received = status.frames_received;
      live.dropped = status.frames_dropped;
      live.latency_ms = status.latency_ms;
      live.recording = recorder.recording();
      live.take_frames = recorder.recording() ? recorder.frames() : 0;
      emit StatusChanged(live);
    }
  }
  if (recorder.recording()) EndTake(*source, recorder, take_id);
  source->Stop();
  LiveStatus live;
  live.state = "disconnected";
  emit StatusChanged(live);
}

}  // namespace facecap::viewer
