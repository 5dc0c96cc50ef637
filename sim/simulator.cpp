#include "sim/simulator.h"

#include <atomic>
#include <cmath>
#include <mutex>
#include <optional>
#include <thread>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/log.h"
#include "core/mpeg4/fap_map.h"
#include "core/options.h"
#include "core/session.h"
#include "core/speech/prompts.h"
#include "core/speech/viseme_map.h"
#include "sim/realistic_face.h"
#include "sim/session_audio.h"
#include "sim/session_writer.h"
#include "sim/simulated_take.h"

namespace facecap::sim {
namespace {

// splitmix64: independent, reproducible streams per take whatever the thread schedule.
std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The realistic actor draws from streams of its own (seed ^ this salt), so the simple actor's
// streams — and every file of a default simulation — stay as they were.
constexpr std::uint64_t kRealisticSalt = 0x5EA1157AC7012345ULL;
constexpr std::uint64_t kGestureTimingSalt = 0x6E57C0DE71A1ULL;  // the realistic actor's gesture clock
constexpr std::uint64_t kSessionVariationSalt = 0xDA7E5E55104EULL;  // the day's departures from the actor
constexpr std::uint64_t kArtefactSalt = 0xA27EFAC75ULL;           // the realistic session's tracker artefacts
constexpr std::uint64_t kPhoneTimingSalt = 0xD07A710115ULL;       // the realistic actor's phone durations

struct Context {
  const SimulationOptions* options;
  const Actor* actor;
  const core::VisemeMap* visemes;
  const core::FapMap* fap_map;
  const FaceShapeBasis* basis;
  core::EspeakFrontEnd* espeak;
  std::vector<int> fap_marker_index;  // layout index of each FapMap marker
  const RealisticActor* realistic = nullptr;  // realistic actor only
  const ActionBasis* action_basis = nullptr;
};

// Lower lip and chin vanish behind the lips during wide openings; lateral markers on the far side
// of a head turn. Chosen by feature point so any layout with MPEG-4 points works.
OcclusionContext MakeOcclusionContext(const Actor& actor, const SimulatedTake& take) {
  OcclusionContext context;
  context.mouth_opening_mm = take.truth.mouth_opening_mm;
  for (const char* point : {"8.2", "8.7", "8.8", "2.1", "2.10"})
    if (int m = actor.layout.FindFeaturePoint(point); m >= 0) context.mouth_markers.push_back(m);
  for (int m = 0; m < actor.layout.size(); ++m) {
    const auto& marker = actor.layout.markers[static_cast<std::size_t>(m)];
    if (marker.role != core::MarkerRole::kFacial || !marker.neutral_mm) continue;
    if (marker.neutral_mm->x() > 30) context.left_markers.push_back(m);
    if (marker.neutral_mm->x() < -30) context.right_markers.push_back(m);
  }
  return context;
}

void SimulateTake(const Context& context, std::size_t index, SimulatedTake& take) {
  const SimulationOptions& options = *context.options;
  std::mt19937_64 rng(MixSeed(options.seed, index));
  std::mt19937_64 actor_rng(MixSeed(options.seed ^ kRealisticSalt, index));
  EmotionStyle style = EmotionStyle::For(take.emotion);
  if (context.realistic) {
    take.realistic.emotion = DrawUtteranceEmotion(take.emotion, context.realistic->options, actor_rng);
    take.realistic.emotion.rate_factor *= context.realistic->session.rate;  // the day's tempo and energy
    take.realistic.emotion.articulation_factor *= context.realistic->session.energy;
    style = BlendedStyle(take.realistic.emotion);
  }
  core::SpeechOptions speech;
  speech.voice = options.voice;
  speech.words_per_minute = style.words_per_minute;
  speech.pitch = style.pitch;
  speech.pitch_range = style.pitch_range;
  const bool own_durations = context.realistic && context.realistic->options.timing.enabled;
  // With durations of its own the actor's rate is a factor of its duration model, so espeak-ng
  // speaks at the emotion's tempo alone (sim/phone_timing.h).
  if (own_durations) speech.words_per_minute /= take.realistic.emotion.rate_factor;
  take.speech = context.espeak->Speak(take.text, speech);
  if (own_durations) {
    const PhoneTimingOptions& timing = context.realistic->options.timing;
    std::mt19937_64 duration_rng(MixSeed(options.seed ^ kPhoneTimingSalt, index));
    take.realistic.timing =
        DrawPhoneTiming(take.speech, *context.visemes, take.realistic.emotion.rate_factor, timing, duration_rng);
    ApplyPhoneTiming(take.realistic.timing, timing, take.speech);
  }

  ArticulationInput input;
  input.utterance = &take.speech;
  input.emotion = take.emotion;
  input.rate_hz = options.rate_hz;
  input.pre_roll_s = options.pre_roll_s;
  input.post_roll_s = options.post_roll_s;
  input.model = options.articulation;
  input.style = context.realistic ? &style : nullptr;
  if (context.realistic) {
    // Its own stream, so the actor's other draws are what they were before timing was added.
    std::mt19937_64 timing_rng(MixSeed(options.seed ^ kGestureTimingSalt, index));
    input.gesture_shift_s = DrawGestureShifts(take.speech.phones.size() + 1, context.realistic->options, timing_rng);
  }
  take.truth = Articulate(input, *context.actor, *context.visemes, *context.basis);
  if (context.realistic)
    ApplyRealisticFace(*context.realistic, *context.actor, *context.action_basis, take.truth, take.realistic, actor_rng);
  take.head_poses = GenerateHeadMotion(take.truth.frames, options.rate_hz, take.truth.stress_times_s, options.head, rng,
                                       &take.head_angles);

  const core::MarkerLayout& layout = context.actor->layout;
  take.markers = core::Take(layout.Names(), take.truth.frames, options.rate_hz);
  take.markers.first_frame = 1;
  take.markers.metadata["description"] = take.id + ": " + take.text;
  for (std::int64_t f = 0; f < take.truth.frames; ++f)
    for (int m = 0; m < layout.size(); ++m) {
      const Eigen::Vector3d head = take.truth.markers_head.row(f).segment<3>(3 * m).transpose();
      take.markers.Position(f, m) = take.head_poses[static_cast<std::size_t>(f)].Apply(head).cast<float>();
    }
  std::vector<double> yaw(take.head_angles.size());
  for (std::size_t f = 0; f < yaw.size(); ++f) yaw[f] = take.head_angles[f].yaw;
  OcclusionContext occlusion = MakeOcclusionContext(*context.actor, take);
  occlusion.yaw_rad = yaw;
  take.tracker_log = ApplyTracker(take.markers, occlusion, options.tracker, rng);
  if (options.unlabelled) take.unlabelled = MakeUnlabelled(take.markers, options.tracker, rng, &take.unlabelled_truth);
  // A real labelled export's artefacts (sim/tracker_artefacts.h), realistic actor only and from a
  // stream of their own; the unlabelled stream above has its own ghosts and swaps instead.
  if (context.realistic) {
    std::mt19937_64 artefact_rng(MixSeed(options.seed ^ kArtefactSalt, index));
    take.artefacts = ApplyTrackerArtefacts(take.markers, take.truth.markers_head, yaw, ArtefactMarkers::FromLayout(layout),
                                           options.artefacts, take.tracker_log, artefact_rng);
  }

  Eigen::MatrixXd facial(take.truth.frames, 3 * static_cast<int>(context.fap_marker_index.size()));
  for (std::size_t k = 0; k < context.fap_marker_index.size(); ++k)
    facial.middleCols<3>(3 * static_cast<int>(k)) = take.truth.markers_head.middleCols<3>(3 * context.fap_marker_index[k]);
  take.faps = context.fap_map->ToFapFrames(facial);
}

template <typename Work>
void ParallelFor(std::size_t count, int threads, const JobControl& job, Work&& work) {
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        if (job.cancel.cancelled()) return;
        work(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;
        return;
      }
      const std::size_t finished = ++done;
      job.Report("simulate takes", 0.8 * static_cast<double>(finished) / static_cast<double>(count));
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
  job.ThrowIfCancelled();
}

}  // namespace

const char* ToString(ActorModel model) { return model == ActorModel::kRealistic ? "realistic" : "simple"; }

bool ParseActorModel(const std::string& text, ActorModel& model) {
  if (text == "simple") model = ActorModel::kSimple;
  else if (text == "realistic") model = ActorModel::kRealistic;
  else return false;
  return true;
}

void SimulationOptions::Check() const {
  CheckOption(!out_dir.empty(), "simulate", "out_dir", "\"\"", "must name a folder");
  CheckOption(sentences >= 1, "simulate", "sentences", sentences, "must be >= 1");
  CheckOption(!emotions.empty(), "simulate", "emotions", "[]", "must list at least one emotion");
  CheckOption(std::isfinite(rate_hz) && rate_hz > 0 && rate_hz <= 2000, "simulate", "rate_hz", rate_hz,
              "must be in (0, 2000]");
  CheckOption(audio_rate_hz >= 8000 && audio_rate_hz <= 192000, "simulate", "audio_rate_hz", audio_rate_hz,
              "must be in [8000, 192000]");
  CheckOption(audio_rate_hz > 4 * rate_hz, "simulate", "audio_rate_hz", audio_rate_hz,
              "must exceed 4 × rate_hz so every frame's sync pulse is resolved");
  CheckOption(pre_roll_s >= 0.05 && post_roll_s >= 0.05, "simulate", "pre_roll_s", pre_roll_s,
              "and post_roll_s must be >= 0.05");
  CheckOption(min_pause_s > 0 && max_pause_s >= min_pause_s, "simulate", "max_pause_s", max_pause_s,
              "must be >= min_pause_s > 0");
  CheckOption(max_drift_ppm >= 0 && max_drift_ppm <= 1000, "simulate", "max_drift_ppm", max_drift_ppm,
              "must be in [0, 1000]");
  CheckOption(aligner_jitter_s >= 0 && aligner_jitter_s <= 0.05, "simulate", "aligner_jitter_s", aligner_jitter_s,
              "must be in [0, 0.05]");
  CheckOption(threads >= 0, "simulate", "threads", threads, "must be >= 0");
  actor.Check();
  if (actor_model == ActorModel::kRealistic) {
    CheckOption(articulation == ArticulationModel::kSecondOrder, "simulate", "actor", "realistic",
                "needs articulation second-order (cohen-massaro is the exact-recovery case; its truth parameters "
                "would not describe the realistic face)");
    realistic.Check();
  }
  head.Check();
  tracker.Check();
  artefacts.Check();
  sync_signal.Check();
}

SimulationSummary Simulate(const SimulationOptions& options, const JobControl& job) {
  options.Check();
  // Everything that can fail on the user's input is loaded and checked before work starts.
  const auto layout_file = options.layout_file.empty() ? core::DataFile("layouts/paper29.json") : options.layout_file;
  const auto map_file = options.fap_map_file.empty() ? core::DataFile("fap_maps/paper29.json") : options.fap_map_file;
  const core::MarkerLayout layout = core::MarkerLayout::Load(layout_file);
  const std::vector<core::Prompt> prompts =
      options.prompts_file.empty() ? core::DefaultPrompts() : core::LoadPrompts(options.prompts_file);
  CheckOption(options.sentences <= static_cast<int>(prompts.size()), "simulate", "sentences", options.sentences,
              "must be <= " + std::to_string(prompts.size()) + ", the number of prompts available");
  const core::VisemeMap visemes = core::VisemeMap::Default();
  core::EspeakFrontEnd espeak;
  {
    core::SpeechOptions probe;
    probe.voice = options.voice;
    espeak.Speak("a", probe);  // throws naming the voice when espeak-ng lacks it
  }
  const bool replaces_earlier = CheckSimulationFolder(options.out_dir, options.replace);
  job.Report("prepare", 0.0);

  std::mt19937_64 session_rng(options.seed);
  Actor actor = MakeActor(layout, options.actor, session_rng);  // advances the session stream as it always did
  const std::uint64_t actor_seed = options.actor_seed.value_or(options.seed);
  if (actor_seed != options.seed) {
    // The same draw from a fresh stream of the actor seed: the identity of session "actor_seed".
    std::mt19937_64 identity_rng(actor_seed);
    actor = MakeActor(layout, options.actor, identity_rng);
  }
  std::optional<RealisticActor> realistic;
  if (options.actor_model == ActorModel::kRealistic) {
    std::mt19937_64 actor_rng(MixSeed(actor_seed ^ kRealisticSalt, ~0ULL));
    realistic = MakeRealisticActor(options.realistic, actor_rng);
    if (actor_seed != options.seed) {
      std::mt19937_64 day_rng(MixSeed(options.seed ^ kSessionVariationSalt, ~0ULL));
      ApplySessionVariation(DrawSessionVariation(options.realistic.session, actor.layout.size(), day_rng), *realistic,
                            actor.layout);
    }
  }
  const core::FapMap fap_map = core::FapMap::Load(map_file, actor.layout, actor.fapu);
  const FaceShapeBasis basis(actor.layout);
  Context context{&options, &actor, &visemes, &fap_map, &basis, &espeak, {}};
  std::optional<ActionBasis> action_basis;
  if (realistic) {
    action_basis.emplace(actor.layout);
    context.realistic = &*realistic;
    context.action_basis = &*action_basis;
  }
  for (const auto& name : fap_map.marker_names()) context.fap_marker_index.push_back(actor.layout.Find(name));

  // Recording order: one block per emotion, the prompts in order within it (as the paper's actor read them).
  std::vector<SimulatedTake> takes;
  for (core::Emotion emotion : options.emotions)
    for (int s = 0; s < options.sentences; ++s) {
      SimulatedTake take;
      const core::Prompt& prompt = prompts[static_cast<std::size_t>(s)];
      take.sentence_id = prompt.id;
      take.text = prompt.text;
      take.emotion = emotion;
      take.id = prompt.id + "-" + core::ToString(emotion) + "-1";
      takes.push_back(std::move(take));
    }
  const int threads = options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  ParallelFor(takes.size(), threads, job, [&](std::size_t i) { SimulateTake(context, i, takes[i]); });

  job.Report("audio", 0.8);
  const SessionClock clock = PlanSession(options, takes, session_rng);
  std::vector<SessionAudio> audio = RenderAudio(options, clock, takes, session_rng);
  // The realistic session's aligner also makes a real one's mistakes; the simple one only jitters.
  const AlignerErrorOptions aligner_errors =
      options.actor_model == ActorModel::kRealistic ? options.realistic.aligner : AlignerErrorOptions::None();
  for (auto& file : audio)
    file.aligner_labels = AlignerLabels(file, clock, options.aligner_jitter_s, aligner_errors, session_rng);

  core::SessionInfo info;
  info.name = options.out_dir.filename().string();
  info.date = "2026-12-12";
  info.actor = "simulated actor (seed " + std::to_string(actor_seed) + ")";
  info.tracker = kSimulatorTracker;
  info.marker_rate_hz = options.rate_hz;
  info.marker_layout = "layout.json";
  info.fapu = actor.fapu;
  info.audio_rate_hz = options.audio_rate_hz;
  info.speech_channel = 0;
  info.sync_channel = 1;
  for (core::Emotion emotion : options.emotions) info.emotions.push_back(core::ToString(emotion));
  info.prompts = "prompts.tsv";
  info.extra["sync"] = options.sync == SyncMode::kLtc ? "ltc" : "pulses";
  info.extra["audio_layout"] = options.audio == AudioMode::kSession ? "session" : "per-take";
  info.extra["articulation"] = ToString(options.articulation);
  info.extra["seed"] = std::to_string(options.seed);
  if (realistic) info.extra["actor"] = ToString(options.actor_model);
  if (actor_seed != options.seed) info.extra["actor_seed"] = std::to_string(actor_seed);
  job.Report("write", 0.9);
  if (replaces_earlier) RemoveSessionData(options.out_dir);
  WriteSimulatedSession(options, info, actor, takes, clock, audio, job, realistic ? &*realistic : nullptr);

  SimulationSummary summary;
  summary.session_dir = options.out_dir;
  summary.takes = static_cast<int>(takes.size());
  for (const auto& take : takes) {
    summary.frames += take.markers.frame_count();
    summary.capture_seconds += take.markers.duration_s();
    summary.gaps += static_cast<int>(take.tracker_log.gaps.size());
    summary.dropped_frames += static_cast<int>(take.tracker_log.dropped_frames.size());
  }
  for (const auto& file : audio) {
    summary.audio_files.push_back(file.file);
    summary.audio_seconds += file.audio.duration_s();
  }
  job.Report("done", 1.0);
  return summary;
}

}  // namespace facecap::sim
