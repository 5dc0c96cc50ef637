#pragma once
// Writes a simulated session in facecap's session layout (docs/session-layout.md).
#include <filesystem>
#include <vector>

#include "core/annotation.h"
#include "core/audio_track.h"
#include "core/session.h"
#include "sim/actor.h"
#include "sim/actor_realistic.h"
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

// session.json "tracker" of every simulated session: how the simulator knows its own sessions.
inline constexpr const char* kSimulatorTracker = "facecap simulator";

// May `out` take a new simulated session? Checked before any work: a new or empty folder; an
// earlier simulated session only with `replace` (its session data — session.json, layout, prompts,
// catalog, takes/, audio/, labels/, truth/ — is removed first, so no take of the old one mixes
// into the new; other files are left alone); a non-empty folder that is not a session only with
// `replace` (nothing in it is removed). A recorded session, or a folder inside a session's
// recorded data, is refused always (core/io/output_paths.h). Throws OptionsError naming the folder.
// Returns whether `out` holds an earlier simulated session that RemoveSessionData must clear
// before the new one is written (done late, so a simulation that fails leaves the old one).
bool CheckSimulationFolder(const std::filesystem::path& out, bool replace);
void RemoveSessionData(const std::filesystem::path& session_dir);

void WriteSimulatedSession(const SimulationOptions& options, const core::SessionInfo& info, const Actor& actor,
                           const std::vector<SimulatedTake>& takes, const SessionClock& clock,
                           const std::vector<SessionAudio>& audio, const JobControl& job,
                           const RealisticActor* realistic = nullptr);

}  // namespace facecap::sim
