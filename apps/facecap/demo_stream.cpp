#include "apps/facecap/demo_stream.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "acquisition/audio/pulse_server.h"
#include "acquisition/audio/session_audio_player.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/recorder/recording_session.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/session.h"
#include "core/take_info.h"

namespace facecap::cli {
namespace {

namespace fs = std::filesystem;

// The session a lab sets up before the day: the actor's details and layout, the prompt list,
// and (standing in for the forced aligner, which needs the day's audio) each sentence's
// time-aligned transcription.
void SetUpSession(const fs::path& simulated, const fs::path& recorded, const std::vector<std::string>& ids) {
  fs::remove_all(recorded);
  fs::create_directories(recorded);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(simulated / name, recorded / name);
  for (const auto& id : ids) {
    fs::create_directories(recorded / "truth" / id);
    fs::copy_file(simulated / "truth" / id / "phones.TextGrid", recorded / "truth" / id / "phones.TextGrid");
  }
}

}  // namespace

StreamResult StreamAndRecord(const fs::path& simulated_session, const fs::path& recorded_session,
                             const std::string& emotion, int max_takes) {
  std::vector<core::Take> served = acq::qtm::EmulatedTracker::LoadSessionTakes(simulated_session, false, emotion);
  if (max_takes > 0 && static_cast<int>(served.size()) > max_takes) served.resize(static_cast<std::size_t>(max_takes));
  std::vector<std::string> ids;
  for (const auto& take : served) ids.push_back(take.metadata.at("take_id"));

  std::unique_ptr<acq::PrivatePulseServer> sound_server;
  try {
    sound_server = std::make_unique<acq::PrivatePulseServer>();
  } catch (const Error& error) {
    throw Error(std::string("the demo records audio through PulseAudio and could not start its own sound server (is "
                            "pulseaudio installed? ./run.sh setup installs it): ") + error.what());
  }
  const acq::AudioSinkOptions sink_options = acq::SessionAudioPlayer::SoundCardSinkOptions(sound_server->server());
  acq::SessionAudioPlayer player(acq::ServedSessionAudio(simulated_session, ids), [&](const acq::AudioFormat& format) {
    return acq::OpenAudioSink(sound_server->sink_url(), format, sink_options);
  });
  player.Start();
  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;           // any free loopback port
  tracker_options.autostart = false;  // the recorder drives the captures, as with QTM in master mode
  tracker_options.capture_start_delay_s = acq::SessionAudioPlayer::kCaptureStartDelayS;
  tracker_options.on_capture_started = [&player](std::size_t take, auto frame0) { player.CaptureStarted(take, frame0); };
  acq::qtm::EmulatedTracker tracker(served, tracker_options);
  tracker.Start();
  std::printf("   emulated QTM tracker on 127.0.0.1:%u, its sound card a PulseAudio null sink (%s)\n", tracker.port(),
              sound_server->server().c_str());

  SetUpSession(simulated_session, recorded_session, ids);
  const core::SessionInfo session = core::SessionInfo::Load(recorded_session / "session.json");
  acq::RecordingOptions options;
  options.source_url = "qtm://127.0.0.1:" + std::to_string(tracker.port());
  options.audio_url = sound_server->monitor_url();
  options.audio.server = sound_server->server();
  options.audio.rate_hz = static_cast<int>(std::lround(session.audio_rate_hz));
  options.audio.channels = std::max(2, std::max(session.speech_channel, session.sync_channel) + 1);
  acq::RecordingWaiter waiter;
  acq::RecordingSession recording(recorded_session, options, waiter.Callbacks());
  recording.Start();
  if (!waiter.WaitForStream(std::chrono::seconds(10)))
    throw Error("the QTM RT client did not connect to the emulated tracker within 10 s");
  std::printf("   QTM RT client connected (protocol 1.28); audio from %s\n", options.audio_url.c_str());

  StreamResult result;
  for (std::size_t k = 0; k < served.size(); ++k) {
    const core::TakeInfo served_info = core::TakeInfo::Load(core::TakeInfoPath(simulated_session, ids[k]));
    acq::TakeRequest request;
    request.info.sentence_id = served_info.sentence_id;
    request.info.text = served_info.text;
    request.info.emotion = served_info.emotion;
    request.info.take_number = core::NextTakeNumber(recorded_session, served_info.sentence_id, served_info.emotion);
    request.info.take_id = core::MakeTakeId(served_info.sentence_id, served_info.emotion, request.info.take_number);
    request.drive_capture = true;
    request.end_with_capture = true;  // the served capture ends by itself
    waiter.ExpectTake();
    recording.StartTake(request);
    // A take lasts as long as the served capture (a few seconds) plus the audio post-roll.
    const acq::RecordingWaiter::Outcome outcome = waiter.WaitForTake(recording, std::chrono::seconds(60));
    if (!outcome.done) throw Error("recording " + request.info.take_id + " did not end within 60 s");
    if (!outcome.finished)
      throw Error("recording " + request.info.take_id + " failed: " + (outcome.errors.empty() ? "" : outcome.errors.front()));
    const acq::TakeSummary& summary = *outcome.finished;
    const core::Take recorded = io::ReadC3d(summary.take_dir / "markers.c3d");
    const bool same = core::SamePositions(served[k], recorded);
    result.mismatched_takes += same ? 0 : 1;
    ++result.takes;
    result.frames += summary.rows;
    result.dropped += summary.dropped_frames;
    result.p99_latency_ms = std::max(result.p99_latency_ms, summary.stats.p99_ms);
    const double audio_s = static_cast<double>(summary.audio_samples) / session.audio_rate_hz;
    result.takes_with_audio += summary.audio_samples > 0 ? 1 : 0;
    result.audio_seconds += audio_s;
    std::printf("   %-20s %4lld frames (%lld dropped), markers %s the served ones; audio %.2f s, frame 0 at %.3f s by "
                "the host clock\n",
                summary.take_id.c_str(), static_cast<long long>(summary.rows),
                static_cast<long long>(summary.dropped_frames), same ? "bit-identical to" : "DIFFERENT from", audio_s,
                summary.audio_offset_estimate_s.value_or(0.0));
  }
  recording.Stop();
  tracker.Stop();
  player.Stop();
  if (!player.error().empty()) throw Error("the emulated sound card stopped playing: " + player.error());
  return result;
}

}  // namespace facecap::cli
