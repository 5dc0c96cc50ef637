#pragma once
// Writes a simulated session in facecap's session layout (docs/session-layout.md).
#include <filesystem>
#include <vector>

#include "core/annotation.h"
#include "core/audio_track.h"
#include "core/session.h"
#include "sim/actor.h"
#include "sim/simulated_take.h"
#include "sim/simulator.h"

namespace facecap::sim {

struct SessionAudio {
  std::string file;  // relative to the session folder, e.g. "audio/session.wav"
  core::AudioTrack audio;
  std::vector<const SimulatedTake*> takes;  // in capture order
  core::Annotation aligner_labels;          // what a forced aligner gives for this file
};

struct SessionClock;

void WriteSimulatedSession(const SimulationOptions& options, const core::SessionInfo& info, const Actor& actor,
                           const std::vector<SimulatedTake>& takes, const SessionClock& clock,
                           const std::vector<SessionAudio>& audio, const JobControl& job);

}  // namespace facecap::sim
