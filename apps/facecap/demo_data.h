#pragma once
// The demo's recording: one take of a simulated session with its truth labels and FAPs, the
// stretch of session audio it was recorded in, and the tracker's sync signal as an analog channel
// (as a QTM analog board would sample it at 10× the frame rate).
#include <filesystem>
#include <string>

#include "core/annotation.h"
#include "core/audio_track.h"
#include "core/fap_sequence.h"
#include "core/take.h"

namespace facecap::cli {

struct DemoRecording {
  std::string take_id;
  core::Take take;
  core::Annotation labels;
  core::AudioTrack audio;
  core::FapSequence faps;
};

// Reads take `take_id` of the simulated session in `session_dir` (docs/session-layout.md).
DemoRecording LoadDemoRecording(const std::filesystem::path& session_dir, const std::string& take_id);

}  // namespace facecap::cli
