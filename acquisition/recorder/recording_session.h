#pragma once
// Recording takes from a live marker source and, optionally, an audio input beside it: the one
// recording workflow that `facecap record`, the studio's Recording panel and the demo all run.
//
// One thread pulls marker frames (MarkerSource) and audio blocks (AudioSource) and feeds the
// crash-safe TakeRecorder while a take runs; requests (start a take, stop it) come from any thread
// and are picked up by that loop, and everything it has to say comes back through callbacks on
// that thread. So a slow disk or a vanished tracker never blocks a caller.
//
// A take:
//   begin  with the next frame, or (begin_with_capture) with the frames of the capture now under
//          way; a driven take (QTM master) first asks the tracker to start a capture;
//   audio  from audio_pre_roll_s before the take's first frame (a short ring of recent audio is
//          kept while idle), through the take, to audio_post_roll_s after its last frame, all into
//          the take's journal (so `facecap recover` restores audio as well as markers);
//   end    on StopTake(), after max_frames, or (end_with_capture) when the tracker's capture ends:
//          its stop event and 200 ms without frames, frame numbers that start again (the next
//          capture: those frames are kept for the next take), the source finishing, or 10 s of
//          silence (the tracker went away); a driven take stops the capture and keeps the frames
//          the tracker still sends;
//   finish markers.c3d, recording.wav, take.json and the catalog row (TakeRecorder::Finish);
//          a take that received no marker frame is not a take: its folder is removed
//          (TakeRecorder::Discard) and take_failed says why (the source's last error), so a
//          tracker that sends nothing usable leaves no empty take in the session or its catalog.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/audio/audio_source.h"
#include "acquisition/marker_source.h"
#include "acquisition/recorder/recorder.h"

namespace facecap::acq {

struct RecordingOptions {
  std::string source_url;            // qtm://HOST[:PORT], replay://FILE[?speed=X], usb://VID:PID
  std::string audio_url;             // pulse://SOURCE; empty = markers only
  AudioSourceOptions audio;          // rate, channels, server of the audio input
  RecorderOptions recorder;
  double audio_pre_roll_s = 0.25;    // audio kept from before a take's first frame (s, 0..2)
  double audio_post_roll_s = 0.25;   // and after its last frame (s, 0..5)
  // Throws OptionsError naming the field.
  void Check() const;
};

struct TakeRequest {
  TakeInfo info;                     // take_id, sentence, prompt, emotion, take number, notes
  bool drive_capture = false;        // QTM master: StartCapture before, StopCapture after
  std::int64_t max_frames = 0;       // end after this many frames; 0 = no limit
  bool begin_with_capture = false;   // begin with the frames of the capture under way
  bool end_with_capture = false;     // end when the tracker's capture ends (see above)
};

struct RecordingStatus {
  SourceStatus markers;
  std::optional<AudioStatus> audio;  // without an audio input: nullopt
  bool recording = false;
  std::string take_id;
  std::uint64_t take_frames = 0;
  std::uint64_t take_audio_samples = 0;
  std::uint64_t durable_frames = 0;  // of the take, fdatasync'd
  // Non-empty when the marker source cannot deliver a stream to record: it could not start (an
  // unreadable replay file) or it refuses what the tracker offers (SourceStatus::refused).
  std::string source_error;
};

// Called on the recording thread. Keep them short (post to another thread for real work).
struct RecordingCallbacks {
  std::function<void(const StreamDescription&)> streaming;  // once the stream is described
  std::function<void(const Frame&)> frame;                  // every frame (throttle in the receiver)
  std::function<void(const RecordingStatus&)> status;       // about four times a second
  std::function<void(const std::string& take_id)> take_started;
  std::function<void(const TakeSummary&)> take_finished;
  std::function<void(const std::string& take_id, const std::string& error)> take_failed;
};

class RecordingSession {
 public:
  // Opens (does not start) the sources. Throws OptionsError for bad options or URLs.
  RecordingSession(std::filesystem::path session_dir, RecordingOptions options, RecordingCallbacks callbacks);
  ~RecordingSession();  // Stop()
  RecordingSession(const RecordingSession&) = delete;
  RecordingSession& operator=(const RecordingSession&) = delete;

  void Start();  // starts the sources and the recording thread
  // Ends a running take (finishing it), stops the sources and joins the thread; idempotent.
  void Stop();

  // Requests, thread-safe; answered by take_started or take_failed, then take_finished.
  void StartTake(TakeRequest request);
  void StopTake();

  bool recording() const { return recording_.load(); }
  bool has_audio() const { return audio_ != nullptr; }
  // The marker stream's description (rate 0 until it streams). Thread-safe.
  StreamDescription description() const;
  const std::filesystem::path& session_dir() const { return session_dir_; }

 private:
  enum class Phase { kIdle, kMarkers, kPostRoll };
  using Clock = std::chrono::steady_clock;

  void Loop();
  void HandleRequests();
  void HandleFrame(const Frame& frame);
  void HandleEvents();
  void DrainAudio();
  void BeginTake(TakeRequest request);
  void EndMarkers();      // the take's marker part is over; audio post-roll follows
  void FinishTake();
  void CheckEndConditions();
  void Record(const Frame& frame);
  void Fail(const std::string& error);  // take_failed for the running take
  void ReportStatus(bool force = false);

  std::filesystem::path session_dir_;
  RecordingOptions options_;
  RecordingCallbacks callbacks_;
  std::unique_ptr<MarkerSource> markers_;
  std::unique_ptr<AudioSource> audio_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, recording_{false};

  mutable std::mutex mutex_;  // guards the requests and description_
  std::optional<TakeRequest> start_request_;
  bool stop_request_ = false;
  StreamDescription description_;

  // Recording thread only.
  TakeRecorder recorder_;
  Phase phase_ = Phase::kIdle;
  TakeRequest take_;
  bool driving_ = false;
  bool streaming_announced_ = false;
  std::deque<Frame> capture_frames_;    // the capture under way, bounded to ~2 s
  std::deque<AudioBlock> audio_ring_;   // recent audio while idle, bounded
  std::int64_t last_number_ = -1;
  std::int64_t last_frame_ns_ = 0;      // host arrival of the newest frame
  std::int64_t take_last_frame_ns_ = 0;
  Clock::time_point last_frame_at_{}, take_began_at_{}, post_roll_deadline_{}, last_status_{};
  bool stop_seen_ = false;
  std::uint64_t take_frames_ = 0;
  std::string source_error_;            // see RecordingStatus::source_error
  std::string last_failure_;            // of the running take, so it is reported once
  bool source_started_ = false;
};

// What the recording thread reports, for a thread that waits on it (`facecap record`, the demo):
// Callbacks() gives the callbacks to make the RecordingSession with; then wait for the stream and
// for each take requested.
class RecordingWaiter {
 public:
  struct Outcome {
    bool done = false;                    // the take finished, or failed without being recorded
    std::optional<TakeSummary> finished;  // when it was recorded
    std::vector<std::string> errors;      // "take <id>: <why>", in order
  };

  // The callbacks to give RecordingSession. They must outlive nothing: the waiter must outlive
  // the session.
  RecordingCallbacks Callbacks();
  // Until the stream is described, the source reports it cannot deliver one
  // (RecordingStatus::source_error), or `timeout`; true when the stream is described.
  bool WaitForStream(std::chrono::milliseconds timeout);
  // Forgets the last take's outcome: call before RecordingSession::StartTake.
  void ExpectTake();
  // Waits up to `timeout` for the take requested since ExpectTake; done = false on timeout, so a
  // caller can poll keys or print status between waits.
  Outcome WaitForTake(const RecordingSession& session, std::chrono::milliseconds timeout);
  RecordingStatus status() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool streaming_ = false;
  std::optional<TakeSummary> finished_;
  std::vector<std::string> errors_;
  RecordingStatus status_;
};

}  // namespace facecap::acq
