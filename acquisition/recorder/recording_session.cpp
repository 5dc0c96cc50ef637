#include "acquisition/recorder/recording_session.h"

#include <time.h>

#include <cmath>
#include <thread>

#include "core/error.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

constexpr auto kQuietAfterStop = std::chrono::milliseconds(200);  // a stopped capture's last frames arrive
constexpr auto kTrackerGone = std::chrono::seconds(10);           // end_with_capture: no frames this long
constexpr auto kNothingCame = std::chrono::seconds(15);           // end_with_capture: not a single frame
constexpr auto kNewCaptureGap = std::chrono::milliseconds(500);   // a pause this long starts a new capture
constexpr double kCaptureBufferS = 2.0;                           // frames of the capture under way kept
constexpr auto kStatusEvery = std::chrono::milliseconds(250);

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t BlockEndNs(const AudioBlock& block, int rate_hz) {
  return block.host_ns + static_cast<std::int64_t>(static_cast<double>(block.frames()) * 1e9 / rate_hz);
}

}  // namespace

void RecordingOptions::Check() const {
  CheckOption(!source_url.empty(), "RecordingOptions", "source_url", "\"\"", "must name a marker source");
  CheckOption(std::isfinite(audio_pre_roll_s) && audio_pre_roll_s >= 0 && audio_pre_roll_s <= 2, "RecordingOptions",
              "audio_pre_roll_s", audio_pre_roll_s, "must be in [0, 2] s");
  CheckOption(std::isfinite(audio_post_roll_s) && audio_post_roll_s >= 0 && audio_post_roll_s <= 5, "RecordingOptions",
              "audio_post_roll_s", audio_post_roll_s, "must be in [0, 5] s");
  recorder.Check();
  if (!audio_url.empty()) audio.Check();
}

RecordingSession::RecordingSession(std::filesystem::path session_dir, RecordingOptions options,
                                   RecordingCallbacks callbacks)
    : session_dir_(std::move(session_dir)),
      options_(std::move(options)),
      callbacks_(std::move(callbacks)),
      recorder_(options_.recorder) {
  options_.Check();
  markers_ = OpenSource(options_.source_url);
  if (!options_.audio_url.empty()) audio_ = OpenAudioSource(options_.audio_url, options_.audio);
}

RecordingSession::~RecordingSession() { Stop(); }

void RecordingSession::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Loop(); });
}

void RecordingSession::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
}

void RecordingSession::StartTake(TakeRequest request) {
  std::lock_guard lock(mutex_);
  start_request_ = std::move(request);
  stop_request_ = false;
}

void RecordingSession::StopTake() {
  std::lock_guard lock(mutex_);
  stop_request_ = true;
}

StreamDescription RecordingSession::description() const {
  std::lock_guard lock(mutex_);
  return description_;
}

void RecordingSession::Loop() {
  // Exceptions never leave this thread: a source that cannot start is reported, not thrown.
  try {
    markers_->Start();
    source_started_ = true;
    if (audio_) audio_->Start();
  } catch (const std::exception& error) {
    source_error_ = std::string(source_started_ ? "the audio source cannot start: " : "the marker source cannot start: ") +
                    error.what();
  }
  if (!source_error_.empty()) {
    ReportStatus(/*force=*/true);
    while (!stop_) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (source_started_) markers_->Stop();
    return;
  }
  while (!stop_) {
    std::optional<Frame> frame = markers_->NextFrame(std::chrono::milliseconds(10));
    DrainAudio();
    // Described once it has streamed at all: a state that flips back within a poll (a tracker
    // whose first frame is malformed) still counts, so the take and its failure can be reported.
    if (!streaming_announced_) {
      const StreamDescription description = markers_->description();
      if (description.rate_hz > 0) {
        {
          std::lock_guard lock(mutex_);
          description_ = description;
        }
        streaming_announced_ = true;
        if (callbacks_.streaming) callbacks_.streaming(description);
      }
    }
    // A frame that arrived before a stop (or a new take) request belongs to the running take;
    // otherwise requests go first, so a take that begins now begins with this frame.
    bool frame_first = false;
    if (frame && phase_ == Phase::kMarkers) {
      std::lock_guard lock(mutex_);
      frame_first = stop_request_ || start_request_.has_value();
    }
    if (frame_first) HandleFrame(*frame);
    HandleRequests();
    if (frame && !frame_first) HandleFrame(*frame);
    HandleEvents();
    CheckEndConditions();
    ReportStatus();
  }
  if (phase_ == Phase::kMarkers) EndMarkers();
  if (phase_ == Phase::kPostRoll) FinishTake();
  markers_->Stop();
  if (audio_) audio_->Stop();
  ReportStatus(/*force=*/true);
}

void RecordingSession::HandleRequests() {
  std::optional<TakeRequest> start;
  bool stop = false;
  {
    std::lock_guard lock(mutex_);
    start.swap(start_request_);
    std::swap(stop, stop_request_);
  }
  if (stop && phase_ == Phase::kMarkers) EndMarkers();
  if (start) {
    // A new take while one runs (a retake): close the running one first, without its post-roll.
    if (phase_ == Phase::kMarkers) EndMarkers();
    if (phase_ == Phase::kPostRoll) FinishTake();
    BeginTake(std::move(*start));
  }
}

void RecordingSession::BeginTake(TakeRequest request) {
  const std::string id = request.info.take_id;
  try {
    const StreamDescription stream = markers_->description();
    if (!(stream.rate_hz > 0))
      throw Error("the source is not streaming yet (" + markers_->status().message + ")");
    if (request.drive_capture) {
      if (!markers_->StartCapture())
        throw Error("the tracker refused to start a capture (TakeControl, New, Start): " +
                    markers_->last_command_error() +
                    ". Is another client master, or a measurement already running? Nothing was recorded.");
      driving_ = true;
      capture_frames_.clear();  // the capture we start is new: nothing before it belongs to the take
    }
    std::optional<JournalAudio> audio;
    if (audio_) audio = JournalAudio{audio_->format(), options_.audio_url};
    recorder_.Begin(session_dir_, request.info, stream, audio);
  } catch (const std::exception& error) {
    if (driving_) {  // the capture we started has no take to go into (e.g. the take exists): stop it
      driving_ = false;
      markers_->StopCapture();
    }
    if (callbacks_.take_failed) callbacks_.take_failed(id, error.what());
    return;
  }
  take_ = std::move(request);
  last_failure_.clear();
  phase_ = Phase::kMarkers;
  recording_ = true;
  stop_seen_ = false;
  take_frames_ = 0;
  take_began_at_ = Clock::now();
  take_last_frame_ns_ = 0;
  // Where the take starts on the host clock: its first frame, for the audio pre-roll.
  std::int64_t first_ns = MonotonicNs();
  if (take_.begin_with_capture && !capture_frames_.empty()) first_ns = capture_frames_.front().received_ns;
  if (audio_) {
    const int rate = audio_->format().rate_hz;
    const auto pre_roll_ns = static_cast<std::int64_t>(options_.audio_pre_roll_s * 1e9);
    try {
      for (const AudioBlock& block : audio_ring_)
        if (BlockEndNs(block, rate) >= first_ns - pre_roll_ns) recorder_.AddAudio(block);
    } catch (const std::exception& error) {
      Fail(error.what());
    }
    audio_ring_.clear();
  }
  if (callbacks_.take_started) callbacks_.take_started(take_.info.take_id);
  if (take_.begin_with_capture)
    for (const Frame& f : capture_frames_) Record(f);
}

void RecordingSession::Record(const Frame& frame) {
  if (phase_ != Phase::kMarkers) return;
  try {
    recorder_.Add(frame);
  } catch (const std::exception& error) {
    // The journal holds every complete record; finishing turns it into a take now.
    Fail(error.what());
    EndMarkers();
    return;
  }
  ++take_frames_;
  take_last_frame_ns_ = frame.received_ns != 0 ? frame.received_ns : MonotonicNs();
  if (take_.max_frames > 0 && static_cast<std::int64_t>(take_frames_) >= take_.max_frames) EndMarkers();
}

void RecordingSession::HandleFrame(const Frame& frame) {
  const auto now = Clock::now();
  // A new capture: frame numbers start again, or the stream resumes after a pause.
  const bool restarted = last_number_ >= 0 && static_cast<std::int64_t>(frame.frame_number) <= last_number_;
  const bool resumed = last_number_ >= 0 && now - last_frame_at_ > kNewCaptureGap;
  if (restarted || resumed) {
    capture_frames_.clear();
    if (restarted && phase_ == Phase::kMarkers && take_.end_with_capture && !driving_) EndMarkers();
  }
  last_number_ = frame.frame_number;
  last_frame_at_ = now;
  last_frame_ns_ = frame.received_ns;
  const double rate = description_.rate_hz > 0 ? description_.rate_hz : 60.0;
  capture_frames_.push_back(frame);
  while (static_cast<double>(capture_frames_.size()) > kCaptureBufferS * rate) capture_frames_.pop_front();
  Record(frame);
  if (callbacks_.frame) callbacks_.frame(frame);
}

void RecordingSession::HandleEvents() {
  for (const SourceEvent& event : markers_->TakeEvents()) {
    if (event.kind == SourceEvent::Kind::kCaptureStarted && phase_ != Phase::kMarkers) capture_frames_.clear();
    if (phase_ != Phase::kMarkers) continue;
    if (event.kind == SourceEvent::Kind::kCaptureStopped && take_frames_ > 0) stop_seen_ = true;
    try {
      recorder_.AddEvent(event);
    } catch (const std::exception&) {
      // Add() reports the same journal failure with the next frame.
    }
  }
}

void RecordingSession::DrainAudio() {
  if (!audio_) return;
  const int rate = audio_->format().rate_hz;
  // Idle: a ring long enough for the pre-roll before the oldest frame a take may begin with.
  const auto keep_ns = static_cast<std::int64_t>((options_.audio_pre_roll_s + kCaptureBufferS + 0.5) * 1e9);
  while (std::optional<AudioBlock> block = audio_->NextBlock(std::chrono::milliseconds(0))) {
    if (phase_ == Phase::kIdle) {
      audio_ring_.push_back(std::move(*block));
      while (!audio_ring_.empty() && BlockEndNs(audio_ring_.front(), rate) < audio_ring_.back().host_ns - keep_ns)
        audio_ring_.pop_front();
      continue;
    }
    try {
      recorder_.AddAudio(*block);
    } catch (const std::exception& error) {
      Fail(error.what());
      if (phase_ == Phase::kMarkers) EndMarkers();
      phase_ = Phase::kPostRoll;
      post_roll_deadline_ = Clock::now();  // finish at once: the journal cannot take more
      return;
    }
    // The post-roll is complete once audio captured after the take's last frame + post-roll came.
    if (phase_ == Phase::kPostRoll &&
        BlockEndNs(*block, rate) >= take_last_frame_ns_ + static_cast<std::int64_t>(options_.audio_post_roll_s * 1e9))
      post_roll_deadline_ = Clock::now();
  }
}

void RecordingSession::EndMarkers() {
  if (phase_ != Phase::kMarkers) return;
  if (driving_) {
    driving_ = false;
    if (!markers_->StopCapture() && callbacks_.take_failed)
      callbacks_.take_failed(take_.info.take_id, "the tracker did not stop the capture (" +
                                                     markers_->last_command_error() +
                                                     "); the take ends here, the tracker may still be capturing");
    // What the tracker sent up to its stop is part of the take.
    while (std::optional<Frame> frame = markers_->NextFrame(std::chrono::milliseconds(0))) {
      Record(*frame);
      last_number_ = frame->frame_number;
      if (phase_ != Phase::kMarkers) break;
    }
  }
  phase_ = Phase::kPostRoll;
  if (take_last_frame_ns_ == 0) take_last_frame_ns_ = MonotonicNs();
  // Without audio there is nothing to wait for; a silent audio input gets a second more.
  const auto post_roll = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(audio_ ? options_.audio_post_roll_s + 1.0 : 0.0));
  post_roll_deadline_ = Clock::now() + post_roll;
}

void RecordingSession::FinishTake() {
  if (phase_ == Phase::kIdle) return;
  if (phase_ == Phase::kMarkers) EndMarkers();
  DrainAudio();
  phase_ = Phase::kIdle;
  recording_ = false;
  const std::string id = take_.info.take_id;
  if (recorder_.frames() == 0) {
    // Nothing to keep: a take of no frames would only stand in the catalog as if recorded.
    const SourceStatus markers = markers_->status();
    const std::string why = !markers.last_error.empty() ? markers.last_error : markers.message;
    const bool removed = recorder_.Discard();
    if (callbacks_.take_failed)
      callbacks_.take_failed(id, "no marker frame arrived during the take (the source: " + why + "); nothing was recorded" +
                                     (removed ? "" : ", but its empty take folder could not be removed"));
    return;
  }
  try {
    const TakeSummary summary = recorder_.Finish();
    if (callbacks_.take_finished) callbacks_.take_finished(summary);
  } catch (const std::exception& error) {
    if (callbacks_.take_failed)
      callbacks_.take_failed(id, std::string(error.what()) +
                                     " — the journal is kept; `facecap recover` or reopening the session finishes it");
  }
}

void RecordingSession::CheckEndConditions() {
  if (phase_ == Phase::kPostRoll) {
    if (Clock::now() >= post_roll_deadline_) FinishTake();
    return;
  }
  if (phase_ != Phase::kMarkers) return;
  const auto now = Clock::now();
  const bool any = take_frames_ > 0;
  const auto quiet = now - (any ? last_frame_at_ : take_began_at_);
  const SourceState state = markers_->status().state;
  if (state == SourceState::kFinished && quiet > kQuietAfterStop) return EndMarkers();
  if (!take_.end_with_capture) return;
  if (stop_seen_ && quiet > kQuietAfterStop) return EndMarkers();
  if (any && quiet > kTrackerGone) return EndMarkers();
  if (!any && quiet > kNothingCame) return EndMarkers();
}

void RecordingSession::Fail(const std::string& error) {
  // Frames and audio meet the same stopped journal (or per-take limit): one report is enough.
  if (error == last_failure_) return;
  last_failure_ = error;
  if (callbacks_.take_failed) callbacks_.take_failed(take_.info.take_id, error);
}

void RecordingSession::ReportStatus(bool force) {
  if (!callbacks_.status) return;
  const auto now = Clock::now();
  if (!force && now - last_status_ < kStatusEvery) return;
  last_status_ = now;
  RecordingStatus status;
  status.markers = markers_->status();
  status.source_error = !source_error_.empty() ? source_error_ : status.markers.refused;
  if (audio_) status.audio = audio_->status();
  status.recording = phase_ != Phase::kIdle;
  if (status.recording) {
    status.take_id = take_.info.take_id;
    status.take_frames = take_frames_;
    status.take_audio_samples = recorder_.audio_samples();
    status.durable_frames = recorder_.durable_frames();
  }
  callbacks_.status(status);
}

RecordingCallbacks RecordingWaiter::Callbacks() {
  RecordingCallbacks callbacks;
  callbacks.streaming = [this](const StreamDescription&) {
    std::lock_guard lock(mutex_);
    streaming_ = true;
    changed_.notify_all();
  };
  callbacks.status = [this](const RecordingStatus& status) {
    std::lock_guard lock(mutex_);
    status_ = status;
    if (!status.source_error.empty()) changed_.notify_all();
  };
  callbacks.take_finished = [this](const TakeSummary& summary) {
    std::lock_guard lock(mutex_);
    finished_ = summary;
    changed_.notify_all();
  };
  callbacks.take_failed = [this](const std::string& id, const std::string& error) {
    std::lock_guard lock(mutex_);
    errors_.push_back("take " + id + ": " + error);
    changed_.notify_all();
  };
  return callbacks;
}

bool RecordingWaiter::WaitForStream(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [this] { return streaming_ || !status_.source_error.empty(); });
  return streaming_;
}

void RecordingWaiter::ExpectTake() {
  std::lock_guard lock(mutex_);
  finished_.reset();
  errors_.clear();
}

RecordingWaiter::Outcome RecordingWaiter::WaitForTake(const RecordingSession& session, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  // A failure while nothing records is a take that could not begin; one during a take is
  // followed by the take's finish.
  const auto over = [&] { return finished_.has_value() || (!errors_.empty() && !session.recording()); };
  Outcome outcome;
  outcome.done = changed_.wait_for(lock, timeout, over);
  outcome.finished = finished_;
  outcome.errors = errors_;
  return outcome;
}

RecordingStatus RecordingWaiter::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

}  // namespace facecap::acq
