#pragma once
// The simulated recording session: a synthetic actor reads prompt sentences in several emotions
// while a simulated tracker captures 3D markers and a simulated audio recorder takes speech plus
// the tracker's sync output. Writes a session folder (docs/session-layout.md) with the recordings,
// the ground truth beside them, and what a forced aligner would give.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/emotion.h"
#include "core/progress.h"
#include "sim/actor.h"
#include "sim/actor_realistic.h"
#include "sim/articulation.h"
#include "sim/head_motion.h"
#include "sim/sync_signal.h"
#include "sim/tracker_artefacts.h"
#include "sim/tracker_model.h"

namespace facecap::sim {

enum class AudioMode { kSession, kPerTake };  // one DAT-style file for the session, or one per take
enum class SyncMode { kPulses, kLtc };
// simple: the 11-articulator actor with held emotion postures (the default, which the accuracy
// tests are calibrated on); realistic: sim/actor_realistic.h (docs/simulator.md).
enum class ActorModel { kSimple, kRealistic };
const char* ToString(ActorModel model);
bool ParseActorModel(const std::string& text, ActorModel& model);

struct SimulationOptions {
  std::filesystem::path out_dir;
  int sentences = 75;  // the first N prompts
  std::vector<core::Emotion> emotions{core::kAllEmotions.begin(), core::kAllEmotions.end()};
  std::uint64_t seed = 1;
  // The actor's identity (face size, marker placement, and the realistic actor's asymmetry, lag,
  // postures, movement amplitudes) comes from this seed; unset = `seed`, one actor per session as
  // before. Sessions with one actor seed and different seeds are one person on different days: with
  // the realistic actor each such session varies by `realistic.session` (docs/simulator.md).
  std::optional<std::uint64_t> actor_seed;
  ArticulationModel articulation = ArticulationModel::kSecondOrder;
  double rate_hz = 60.0;
  bool unlabelled = false;  // also write markers_unlabelled.c3d per take
  bool replace = false;     // out_dir may hold an earlier simulated session, which is replaced (--force)
  AudioMode audio = AudioMode::kSession;
  SyncMode sync = SyncMode::kPulses;
  double audio_rate_hz = 48000.0;
  std::string voice = "sv";
  double pre_roll_s = 0.5, post_roll_s = 0.5;
  double min_pause_s = 1.5, max_pause_s = 4.0;  // silence between captures in a session recording
  double max_drift_ppm = 5.0;                    // audio clock drift drawn from ±this
  double aligner_jitter_s = 0.008;               // forced-aligner boundary error (uniform ±)
  int threads = 0;                               // 0 = hardware concurrency
  std::filesystem::path layout_file;             // empty = data/layouts/paper29.json
  std::filesystem::path fap_map_file;            // empty = data/fap_maps/paper29.json
  std::filesystem::path prompts_file;            // empty = data/prompts/sv_sentences.tsv
  ActorOptions actor;
  ActorModel actor_model = ActorModel::kSimple;
  RealisticActorOptions realistic;  // used with actor_model = kRealistic
  HeadMotionOptions head;
  TrackerOptions tracker;
  TrackerArtefactOptions artefacts;  // realistic actor only: swaps, spikes, far cheek, jumps (sim/tracker_artefacts.h)
  SyncSignalOptions sync_signal;

  // Throws OptionsError naming the field (before any work starts).
  void Check() const;
};

struct SimulationSummary {
  std::filesystem::path session_dir;
  int takes = 0;
  std::int64_t frames = 0;
  double capture_seconds = 0.0;
  double audio_seconds = 0.0;
  int gaps = 0;
  int dropped_frames = 0;
  std::vector<std::string> audio_files;  // relative to session_dir
};

// Throws OptionsError for bad options, Error when espeak-ng lacks the voice or data files are
// missing — all before anything is written; IoError when the output cannot be written.
SimulationSummary Simulate(const SimulationOptions& options, const JobControl& job = {});

}  // namespace facecap::sim
