#pragma once
// The demo's acquisition step, as a lab's capture day: the simulated session's takes of one
// emotion served by the emulated QTM tracker on a loopback port while its sound card (a private
// PulseAudio daemon's null sink) plays each take's audio — speech and the tracker's sync pulses —
// as the capture runs; recorded through the same workflow `facecap record --audio` runs
// (acq::RecordingSession: a QTM RT client for the markers, the sink's monitor for the audio, the
// crash-safe journal) into a new session, and compared with what was served.
#include <filesystem>
#include <string>

namespace facecap::cli {

struct StreamResult {
  int takes = 0;
  long long frames = 0, dropped = 0;
  int mismatched_takes = 0;  // recorded markers that differ from the served ones (must be 0)
  int takes_with_audio = 0;  // takes whose recording.wav holds audio (must be all)
  double audio_seconds = 0.0;
  double p99_latency_ms = 0.0;
};

// Streams at the tracker's real frame rate, so the demo passes `max_takes` (the first takes by
// id; 0 = all) to keep its length independent of the session size. Throws Error when the sound
// server cannot start (PulseAudio missing: run ./run.sh setup) or a take cannot be recorded.
StreamResult StreamAndRecord(const std::filesystem::path& simulated_session, const std::filesystem::path& recorded_session,
                             const std::string& emotion, int max_takes = 0);

}  // namespace facecap::cli
