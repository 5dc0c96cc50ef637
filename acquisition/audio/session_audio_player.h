#pragma once
// The emulated tracker's companion hardware: an audio interface that hears the session. While the
// emulated QTM tracker serves a session's takes, this plays each take's recorded audio (speech and
// the tracker's sync signal — pulses or LTC, with the recorder's clock drift, exactly as the
// session holds it) into an AudioSink in real time, starting as the tracker starts the capture.
// A recorder listening to that sink (its monitor) then gets what a sound card beside a real
// tracker would: audio whose sync channel prep can match to the recorded frames.
//
// Between captures the sink gets silence, so its latency stays steady. Like a hardware sync output,
// the audio is meant to play in step with the capture, not a buffer's length after it: when the
// tracker announces a capture's frame 0 in advance (CaptureStarted with its time), the take's audio
// is placed in the sink's stream so that frame 0 is heard at that moment, and a sink buffer of a
// few hundred milliseconds (SoundCardSinkOptions) rides out a busy machine's scheduling stalls
// without a gap in the sync signal.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/audio/audio_source.h"
#include "core/audio_track.h"

namespace facecap::acq {

// Where one served take lies in its session's audio.
struct ServedTakeAudio {
  std::string take_id;
  std::filesystem::path file;  // the recording that holds the take
  double frame0_s = 0.0;       // audio time of the take's frame 0 in `file`
  double duration_s = 0.0;     // audio seconds the take lasts (frames / rate × (1 + drift))
};

// The audio of `take_ids` (folders under <session>/takes) as the tracker-sim serves them: the
// take's audio_file, and where its frame 0 lies in it from truth/<id>/sync.json (a simulated
// session: the simulator's truth, as the hardware would play it) or else from the take's last
// prep sync fit. Throws Error naming the take when it has no audio or neither is known.
std::vector<ServedTakeAudio> ServedSessionAudio(const std::filesystem::path& session_dir,
                                                const std::vector<std::string>& take_ids);

struct SessionAudioPlayerOptions {
  double lead_s = 0.05;  // audio played before a take's frame 0 (its first sync edge stays whole)
  double tail_s = 0.1;   // and after its last frame
  double chunk_ms = 10;  // write granularity
  void Check() const;    // throws OptionsError naming the field
};

class SessionAudioPlayer {
 public:
  // Reads every file the takes use (once each), then opens the sink with their rate and channel
  // count through `open_sink` (e.g. OpenAudioSink with a URL). Throws IoError/FormatError for
  // unreadable files, Error when there are no takes or the files disagree in rate or channels,
  // and what `open_sink` throws.
  using SinkOpener = std::function<std::unique_ptr<AudioSink>(const AudioFormat&)>;
  SessionAudioPlayer(std::vector<ServedTakeAudio> takes, const SinkOpener& open_sink,
                     SessionAudioPlayerOptions options = {});
  ~SessionAudioPlayer();  // Stop()
  SessionAudioPlayer(const SessionAudioPlayer&) = delete;
  SessionAudioPlayer& operator=(const SessionAudioPlayer&) = delete;

  void Start();  // the playing thread
  void Stop();   // idempotent
  // From the tracker's clock thread: take `index` (into the takes given) starts; its frame 0 is
  // due at `frame0`, or now when not given. Audio that can no longer be heard in time plays late,
  // whole. Non-blocking.
  void CaptureStarted(std::size_t index, std::optional<std::chrono::steady_clock::time_point> frame0 = std::nullopt);

  // The sink of the emulated sound card: `server` ("" = the user's), a buffer deep enough to
  // absorb stalls of a loaded machine (kSoundCardBufferMs). A tracker that announces captures at
  // least this long ahead keeps the audio in step with the frames.
  static constexpr int kSoundCardBufferMs = 300;
  static AudioSinkOptions SoundCardSinkOptions(const std::string& server);
  // The tracker's start delay that keeps this player in step: a little more than the buffer.
  static constexpr double kCaptureStartDelayS = kSoundCardBufferMs / 1000.0 + 0.1;

  std::uint64_t takes_started() const { return takes_started_.load(); }
  // Why playing stopped (the sink failed), empty while it plays.
  std::string error() const;

 private:
  void Loop();

  std::vector<ServedTakeAudio> takes_;
  std::unique_ptr<AudioSink> sink_;
  SessionAudioPlayerOptions options_;
  std::map<std::filesystem::path, std::shared_ptr<const core::AudioTrack>> files_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> pending_{-1};  // a take whose capture just started
  std::atomic<std::int64_t> pending_frame0_ns_{0};  // and when its frame 0 is due (0 = now)
  std::atomic<std::uint64_t> takes_started_{0};
  mutable std::mutex error_mutex_;
  std::string error_;
};

}  // namespace facecap::acq
