// facecap simulate --out DIR [...]: a simulated recording session with ground truth
// (docs/session-layout.md). Every option is checked before any work starts.
#include <cstdio>
#include <optional>
#include <sstream>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/option_flags.h"
#include "core/error.h"
#include "sim/simulator.h"

namespace facecap::cli {
namespace {

std::vector<core::Emotion> ParseEmotions(const std::string& list) {
  if (list == "all") return {core::kAllEmotions.begin(), core::kAllEmotions.end()};
  std::vector<core::Emotion> emotions;
  std::stringstream stream(list);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const auto emotion = core::ParseEmotion(item);
    if (!emotion)
      throw OptionsError("--emotions: unknown emotion \"" + item +
                         "\"; use all or a comma-separated list of neutral, happy, sad, surprised, disgusted, afraid, angry");
    emotions.push_back(*emotion);
  }
  return emotions;
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto* command = app.add_subcommand("simulate", "Simulate a recording session (markers, audio, sync, labels) with ground truth");
  struct Args {
    std::string out, emotions = "all", articulation = "second-order", gaps = "default", audio = "session",
                     sync = "pulses", actor = "simple";
    int sentences = 75;
    std::uint64_t seed = 1;
    std::optional<std::uint64_t> actor_seed;
    double rate = 60, noise = 0.2;
    bool unlabelled = false, quiet = false, force = false;
  };
  auto args = std::make_shared<Args>();
  command->add_option("--out", args->out, "Session folder to write")->required();
  command->add_option("--sentences", args->sentences, "Number of prompt sentences (the first N)")->capture_default_str();
  command->add_option("--emotions", args->emotions, "all, or a list such as neutral,happy,sad")->capture_default_str();
  command->add_option("--seed", args->seed, "Seed: the same seed gives byte-identical marker files")->capture_default_str();
  command->add_option("--actor-seed", args->actor_seed,
                      "Seed of the actor's identity (default: --seed). One actor seed with several --seed values is "
                      "one person recorded on several days; with --actor realistic each such session varies "
                      "(markers re-glued, energy, rate, posture amplitudes, skin slide; docs/simulator.md)");
  command->add_option("--articulation", args->articulation, "second-order or cohen-massaro")
      ->check(CLI::IsMember({"second-order", "cohen-massaro"}))
      ->capture_default_str();
  command->add_option("--actor", args->actor,
                      "simple: 11 linear articulators, each emotion a held posture (what the accuracy figures are "
                      "measured on); realistic: 30 actions with left/right asymmetry, non-linear lips, blinks, "
                      "breathing and swallowing, emotion as a per-utterance process (intensity, mixes, onset/offset, "
                      "speaking rate) and forehead/ear reference markers that slide with the skin "
                      "(docs/simulator.md; needs --articulation second-order)")
      ->check(CLI::IsMember({"simple", "realistic"}))
      ->capture_default_str();
  command->add_option("--rate", args->rate, "Marker frame rate, Hz")->capture_default_str();
  command->add_option("--noise-mm", args->noise, "Marker noise σ, mm")->capture_default_str();
  command->add_option("--gaps", args->gaps, "Occlusion gaps: none, default or heavy")
      ->check(CLI::IsMember({"none", "default", "heavy"}))
      ->capture_default_str();
  command->add_flag("--unlabelled", args->unlabelled, "Also write the unlabelled stream (markers_unlabelled.c3d)");
  command->add_option("--audio", args->audio, "session (one DAT-style file) or per-take")
      ->check(CLI::IsMember({"session", "per-take"}))
      ->capture_default_str();
  command->add_option("--sync", args->sync, "Sync channel: pulses or ltc")
      ->check(CLI::IsMember({"pulses", "ltc"}))
      ->capture_default_str();
  // The realistic session's labelled-stream artefacts, described once (sim/tracker_artefacts.h).
  auto artefact_flags = std::make_shared<OptionFlags>();
  artefact_flags->Add(command, sim::TrackerArtefactOptionTable(), "Tracker artefacts (--actor realistic)");
  // The realistic actor's phone durations, described once (sim/phone_timing.h).
  auto timing_flags = std::make_shared<OptionFlags>();
  timing_flags->Add(command, sim::PhoneTimingOptionTable(), "Phone timing (--actor realistic)");
  command->add_flag("--quiet", args->quiet, "No progress output");
  AddForceFlag(command, args->force);
  command->callback([args, artefact_flags, timing_flags] {
    sim::SimulationOptions options;
    options.out_dir = args->out;
    options.sentences = args->sentences;
    options.emotions = ParseEmotions(args->emotions);
    options.seed = args->seed;
    options.actor_seed = args->actor_seed;
    sim::ParseArticulationModel(args->articulation, options.articulation);
    sim::ParseActorModel(args->actor, options.actor_model);
    options.rate_hz = args->rate;
    options.tracker.noise_mm = args->noise;
    sim::ParseGapLevel(args->gaps, options.tracker.gaps);
    options.unlabelled = args->unlabelled;
    options.artefacts = artefact_flags->Resolve(sim::TrackerArtefactOptionTable(), options.artefacts);
    options.realistic.timing = timing_flags->Resolve(sim::PhoneTimingOptionTable(), options.realistic.timing);
    options.replace = args->force;
    options.audio = args->audio == "per-take" ? sim::AudioMode::kPerTake : sim::AudioMode::kSession;
    options.sync = args->sync == "ltc" ? sim::SyncMode::kLtc : sim::SyncMode::kPulses;
    JobControl job;
    if (!args->quiet) job.progress = ProgressPrinter("simulate");
    const sim::SimulationSummary summary = sim::Simulate(options, job);
    if (!args->quiet) EndProgressLine();
    std::printf("simulated %d takes (%lld frames, %.1f s of capture, %d gaps, %d dropped frames) and %.1f s of audio "
                "in %zu file(s) → %s\n",
                summary.takes, static_cast<long long>(summary.frames), summary.capture_seconds, summary.gaps,
                summary.dropped_frames, summary.audio_seconds, summary.audio_files.size(), summary.session_dir.c_str());
  });
}

}  // namespace facecap::cli
