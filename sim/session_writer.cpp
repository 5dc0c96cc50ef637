#include "sim/session_writer.h"

#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "core/io/textgrid.h"
#include "core/mpeg4/fap_table.h"
#include "core/take_info.h"
#include "sim/session_audio.h"

namespace facecap::sim {
namespace {

namespace fs = std::filesystem;
using io::FormatDouble;

void WriteJson(const fs::path& path, const nlohmann::ordered_json& json) {
  io::WriteFileAtomically(path, json.dump(2) + "\n");
}

std::string MarkersHeadCsv(const core::MarkerLayout& layout, const Eigen::MatrixXd& markers, std::int64_t first_frame) {
  std::string out = "frame";
  for (const auto& marker : layout.markers)
    for (const char* axis : {"_x", "_y", "_z"}) out += "," + marker.name + axis;
  out += "\n";
  for (Eigen::Index f = 0; f < markers.rows(); ++f) {
    out += std::to_string(first_frame + f);
    for (Eigen::Index c = 0; c < markers.cols(); ++c) out += "," + FormatDouble(markers(f, c));
    out += "\n";
  }
  return out;
}

std::string HeadPoseCsv(const std::vector<HeadPose>& poses, std::int64_t first_frame) {
  std::string out = "frame,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n";
  for (std::size_t f = 0; f < poses.size(); ++f) {
    out += std::to_string(first_frame + static_cast<std::int64_t>(f));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out += "," + FormatDouble(poses[f].rotation(r, c));
    for (int k = 0; k < 3; ++k) out += "," + FormatDouble(poses[f].translation[k]);
    out += "\n";
  }
  return out;
}

std::string FapsCsv(const Eigen::MatrixXd& faps, std::int64_t first_frame) {
  std::string out = "frame";
  for (int id : core::MarkerFapIds()) out += ",fap" + std::to_string(id);
  out += "\n";
  for (Eigen::Index f = 0; f < faps.rows(); ++f) {
    out += std::to_string(first_frame + f);
    for (Eigen::Index c = 0; c < faps.cols(); ++c) out += "," + FormatDouble(faps(f, c));
    out += "\n";
  }
  return out;
}

std::string ArticulatorsCsv(const Eigen::MatrixXd& values, std::int64_t first_frame) {
  std::string out = "frame";
  for (int a = 0; a < kArticulatorCount; ++a) out += std::string(",") + ArticulatorName(a);
  out += "\n";
  for (Eigen::Index f = 0; f < values.rows(); ++f) {
    out += std::to_string(first_frame + f);
    for (Eigen::Index c = 0; c < values.cols(); ++c) out += "," + FormatDouble(values(f, c));
    out += "\n";
  }
  return out;
}

core::TakeInfo TakeRecord(const SimulationOptions& options, const SimulatedTake& take, const core::MarkerLayout& layout) {
  core::TakeInfo info;
  info.take_id = take.id;
  info.sentence_id = take.sentence_id;
  info.text = take.text;
  info.emotion = core::ToString(take.emotion);
  info.take_number = take.take_number;
  info.rate_hz = options.rate_hz;
  info.frames = take.markers.frame_count();
  info.first_frame = take.markers.first_frame;
  info.capture_start_s = take.capture_start_s;
  info.timecode = take.timecode.ToString();
  info.timecode_fps = options.sync_signal.ltc_fps;
  if (options.unlabelled) info.markers_unlabelled = "markers_unlabelled.c3d";
  info.audio_file = take.audio_file;
  info.dropped_frames.assign(take.tracker_log.dropped_frames.begin(), take.tracker_log.dropped_frames.end());
  for (const auto& gap : take.tracker_log.gaps)
    info.gaps.push_back({layout.markers[static_cast<std::size_t>(gap.marker)].name, gap.first_frame, gap.frames, gap.cause});
  // No time stamp: a simulated session is a function of its options and seed, file for file.
  info.history.push_back({core::Stage::kSimulate, core::ToString(core::Stage::kSimulate), "",
                          {{"articulation", ToString(options.articulation)}, {"seed", options.seed}}});
  return info;
}

nlohmann::ordered_json CohenMassaroJson(const SimulatedTake& take) {
  nlohmann::ordered_json json;
  json["type"] = "cohen-massaro";
  json["formulation"] = "docs/model.md";
  json["articulators"] = nlohmann::ordered_json::array();
  for (int a = 0; a < kArticulatorCount; ++a) {
    const auto& p = take.truth.cohen_massaro.per_articulator[static_cast<std::size_t>(a)];
    nlohmann::ordered_json entry{{"name", ArticulatorName(a)}, {"target", p.target}};
    for (const char* key : {"magnitude", "theta", "phi", "alpha"}) entry[key] = nlohmann::ordered_json::array();
    for (const auto& d : p.dominance) {
      entry["magnitude"].push_back(d.magnitude);
      entry["theta"].push_back(d.theta);
      entry["phi"].push_back(d.phi);
      entry["alpha"].push_back(d.alpha);
    }
    json["articulators"].push_back(entry);
  }
  return json;
}

// The realistic actor's truth (docs/session-layout.md): actions, emotion process, reference slide.
void WriteRealisticTruth(const core::MarkerLayout& layout, const SimulatedTake& take, const fs::path& truth_dir) {
  const RealisticTruth& truth = take.realistic;
  const std::int64_t first = take.markers.first_frame;
  std::string actions = "frame";
  for (int a = 0; a < kActionCount; ++a) actions += std::string(",") + ActionName(a);
  actions += ",emotion_weight,mix_weight\n";
  for (Eigen::Index f = 0; f < truth.actions.rows(); ++f) {
    actions += std::to_string(first + f);
    for (Eigen::Index c = 0; c < truth.actions.cols(); ++c) actions += "," + FormatDouble(truth.actions(f, c));
    actions += "," + FormatDouble(truth.emotion_weight[f]) + "," + FormatDouble(truth.mix_weight[f]) + "\n";
  }
  io::WriteFileAtomically(truth_dir / "actions.csv", actions);
  std::string slide = "frame";
  for (int marker : truth.reference_markers)
    for (const char* axis : {"_dx", "_dy", "_dz"}) slide += "," + layout.markers[static_cast<std::size_t>(marker)].name + axis;
  slide += "\n";
  for (Eigen::Index f = 0; f < truth.reference_slide.rows(); ++f) {
    slide += std::to_string(first + f);
    for (Eigen::Index c = 0; c < truth.reference_slide.cols(); ++c) slide += "," + FormatDouble(truth.reference_slide(f, c));
    slide += "\n";
  }
  io::WriteFileAtomically(truth_dir / "reference_slide.csv", slide);
  // The movements' own clock: the phones at the times their gestures have (segments and phones
  // correspond one to one, the pre- and post-roll silences included).
  core::LabelTier gestures = take.truth.phones;
  gestures.name = "gestures";
  for (std::size_t k = 0; k < gestures.intervals.size() && k < take.truth.segments.size(); ++k) {
    gestures.intervals[k].start_s = take.truth.segments[k].start_s;
    gestures.intervals[k].end_s = take.truth.segments[k].end_s;
  }
  core::Annotation gesture_grid;
  gesture_grid.end_s = take.markers.duration_s();
  gesture_grid.tiers = {std::move(gestures)};
  io::WriteTextGrid(gesture_grid, truth_dir / "gestures.TextGrid");
  const UtteranceEmotion& e = truth.emotion;
  nlohmann::ordered_json json{{"primary", core::ToString(e.primary)},
                              {"intensity", e.intensity},
                              {"secondary", e.secondary ? nlohmann::ordered_json(core::ToString(*e.secondary)) : nlohmann::ordered_json(nullptr)},
                              {"secondary_weight", e.secondary_weight},
                              {"onset_s", e.onset_s},
                              {"onset_duration_s", e.onset_duration_s},
                              {"offset_s", e.offset_s},
                              {"offset_duration_s", e.offset_duration_s},
                              {"end_level", e.end_level},
                              {"rate_factor", e.rate_factor},
                              {"articulation_factor", e.articulation_factor},
                              {"breath_amplitude", truth.breath_amplitude},
                              {"resting_offset_mm", [&] {
                                 nlohmann::ordered_json offsets;
                                 for (int a = 0; a < kActionCount; ++a) offsets[ActionName(a)] = truth.resting_offset[a];
                                 return offsets;
                               }()},
                              {"swallow_s", truth.swallow_s >= 0 ? nlohmann::ordered_json(truth.swallow_s) : nlohmann::ordered_json(nullptr)},
                              {"blink_times_s", truth.blink_times_s}};
  WriteJson(truth_dir / "emotion.json", json);
  // The sound's own durations beside espeak-ng's (sim/phone_timing.h); the utterance starts after
  // the pre-roll, the truth phones' first interval.
  if (truth.timing.applied && !take.truth.phones.intervals.empty())
    io::WriteFileAtomically(truth_dir / "phone_timing.csv",
                            PhoneTimingCsv(truth.timing, take.truth.phones.intervals.front().end_s));
}

nlohmann::ordered_json RealisticActorJson(const RealisticActor& realistic) {
  nlohmann::ordered_json json;
  json["right_lag_s"] = realistic.right_lag_s;
  nlohmann::ordered_json gains, background;
  for (int a = 0; a < kActionCount; ++a) {
    gains[ActionName(a)] = realistic.side_gain[a];
    background[ActionName(a)] = realistic.background_mm[a];
  }
  json["side_gain"] = gains;
  json["background_mm"] = background;
  nlohmann::ordered_json postures;
  for (core::Emotion emotion : core::kAllEmotions) {
    nlohmann::ordered_json posture;
    for (int a = 0; a < kActionCount; ++a)
      if (const double mm = realistic.posture[static_cast<std::size_t>(emotion)][a]; mm != 0.0) posture[ActionName(a)] = mm;
    postures[core::ToString(emotion)] = posture.is_null() ? nlohmann::ordered_json::object() : posture;
  }
  json["posture_mm"] = postures;
  json["phone_timing"] = PhoneTimingOptionTable().ToJson(realistic.options.timing);
  return json;
}

// What this session of the actor changed (docs/session-layout.md, truth/session.json): absent in
// the actor's reference session (actor seed = seed), where nothing varied.
nlohmann::ordered_json SessionVariationJson(const RealisticActor& realistic, const core::MarkerLayout& layout,
                                            const SimulationOptions& options) {
  const SessionVariation& v = realistic.session;
  nlohmann::ordered_json json;
  json["actor_seed"] = options.actor_seed.value_or(options.seed);
  json["energy"] = v.energy;
  json["rate"] = v.rate;
  nlohmann::ordered_json postures, shifts;
  for (core::Emotion emotion : core::kAllEmotions) postures[core::ToString(emotion)] = v.posture_scale[static_cast<std::size_t>(emotion)];
  json["posture_scale"] = postures;
  json["slide_scale"] = {{"forehead_raise", v.forehead_raise_scale}, {"forehead_lower", v.forehead_lower_scale},
                         {"forehead_squeeze", v.forehead_squeeze_scale}, {"ear_jaw", v.ear_scale}};
  const RealisticActorOptions& o = realistic.options;
  json["slide_gain"] = {{"forehead_raise", o.forehead_slide_raise}, {"forehead_lower", o.forehead_slide_lower},
                        {"forehead_squeeze", o.forehead_slide_squeeze}, {"ear_jaw", o.ear_slide_jaw}};
  for (std::size_t m = 0; m < v.marker_shift_mm.size() && m < layout.markers.size(); ++m)
    shifts[layout.markers[m].name] = {v.marker_shift_mm[m].x(), v.marker_shift_mm[m].y(), v.marker_shift_mm[m].z()};
  json["marker_shift_mm"] = shifts;
  return json;
}

void WriteTake(const SimulationOptions& options, const Actor& actor, const SimulatedTake& take,
               const SessionClock& clock) {
  const fs::path take_dir = options.out_dir / "takes" / take.id;
  const fs::path truth_dir = options.out_dir / "truth" / take.id;
  fs::create_directories(take_dir);
  fs::create_directories(truth_dir);
  io::WriteC3d(take.markers, take_dir / "markers.c3d");
  if (options.unlabelled) io::WriteC3d(take.unlabelled, take_dir / "markers_unlabelled.c3d");
  TakeRecord(options, take, actor.layout).Save(take_dir / "take.json");

  const std::int64_t first = take.markers.first_frame;
  io::WriteFileAtomically(truth_dir / "markers_head.csv", MarkersHeadCsv(actor.layout, take.truth.markers_head, first));
  io::WriteFileAtomically(truth_dir / "head_pose.csv", HeadPoseCsv(take.head_poses, first));
  io::WriteFileAtomically(truth_dir / "faps.csv", FapsCsv(take.faps, first));
  io::WriteFileAtomically(truth_dir / "articulators.csv", ArticulatorsCsv(take.truth.articulators, first));
  core::Annotation phones;
  phones.end_s = take.markers.duration_s();
  phones.tiers = {take.truth.words, take.truth.phones};
  io::WriteTextGrid(phones, truth_dir / "phones.TextGrid");
  nlohmann::ordered_json sync{{"audio_file", take.audio_file}, {"offset_s", take.audio_offset_s},
                              {"drift_ppm", clock.drift_ppm}, {"timecode", take.timecode.ToString()}};
  WriteJson(truth_dir / "sync.json", sync);
  nlohmann::ordered_json tracker{{"noise_mm", options.tracker.noise_mm}, {"gaps", ToString(options.tracker.gaps)}};
  tracker["stress_times_s"] = take.truth.stress_times_s;
  if (options.unlabelled) {
    tracker["unlabelled"] = nlohmann::ordered_json::array();
    for (const auto& track : take.unlabelled_truth)
      tracker["unlabelled"].push_back({{"track", track.name},
                                       {"marker", track.marker >= 0 ? nlohmann::ordered_json(actor.layout.markers[static_cast<std::size_t>(track.marker)].name) : nlohmann::ordered_json(nullptr)},
                                       {"first_frame", track.first_frame}, {"frames", track.frames},
                                       {"swapped_to", track.tail_marker >= 0 ? nlohmann::ordered_json(actor.layout.markers[static_cast<std::size_t>(track.tail_marker)].name) : nlohmann::ordered_json(nullptr)},
                                       {"swap_frame", track.switch_frame}});
  }
  if (options.actor_model == ActorModel::kRealistic) {
    tracker["artefacts"] = TrackerArtefactOptionTable().ToJson(options.artefacts);
    io::WriteFileAtomically(truth_dir / "artefacts.csv", ArtefactsCsv(take.artefacts, actor.layout, first));
  }
  WriteJson(truth_dir / "tracker.json", tracker);
  if (options.articulation == ArticulationModel::kCohenMassaro)
    WriteJson(truth_dir / "cohen_massaro.json", CohenMassaroJson(take));
  if (take.realistic.present) WriteRealisticTruth(actor.layout, take, truth_dir);
}

}  // namespace

bool CheckSimulationFolder(const fs::path& out, bool replace) {
  const io::OutputCheck check{"simulate --out", {}, replace};
  if (!io::IsSessionFolder(out)) {
    io::CheckOutputFolder(out, check);
    return false;
  }
  const core::SessionInfo earlier = core::SessionInfo::Load(out / "session.json");
  if (earlier.tracker != kSimulatorTracker)
    throw OptionsError("simulate --out " + out.string() + ": is a recorded session (tracker \"" + earlier.tracker +
                       "\"); the simulator never writes into one — choose another folder");
  if (!replace)
    throw OptionsError("simulate --out " + out.string() +
                       ": already holds a simulated session; pass --force to replace it");
  return true;
}

void RemoveSessionData(const fs::path& out) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out, ec)) {
    if (io::SessionDataReason(entry.path()).has_value() && fs::remove_all(entry.path(), ec) == static_cast<std::uintmax_t>(-1))
      throw IoError("simulate: cannot remove " + entry.path().string() + " of the earlier simulated session: " +
                    ec.message());
  }
  if (ec) throw IoError("simulate: cannot list " + out.string() + ": " + ec.message());
}

void WriteSimulatedSession(const SimulationOptions& options, const core::SessionInfo& info, const Actor& actor,
                           const std::vector<SimulatedTake>& takes, const SessionClock& clock,
                           const std::vector<SessionAudio>& audio, const JobControl& job,
                           const RealisticActor* realistic) {
  fs::create_directories(options.out_dir / "audio");
  fs::create_directories(options.out_dir / "labels");
  fs::create_directories(options.out_dir / "truth");
  info.Save(options.out_dir / "session.json");
  nlohmann::ordered_json layout = nlohmann::ordered_json::parse(actor.layout.ToJsonText());
  layout["fapu"] = nlohmann::ordered_json::parse(core::FapuToJson(actor.fapu));
  WriteJson(options.out_dir / "layout.json", layout);
  std::string prompts = "# the prompts of this session: id<TAB>text\n";
  for (const auto& take : takes)
    if (prompts.find("\n" + take.sentence_id + "\t") == std::string::npos)
      prompts += take.sentence_id + "\t" + take.text + "\n";
  io::WriteFileAtomically(options.out_dir / "prompts.tsv", prompts);
  nlohmann::ordered_json session_truth{{"drift_ppm", clock.drift_ppm},
                                       {"audio_offset_s", clock.offset_s},
                                       {"timecode_zero", clock.timecode_zero.ToString()},
                                       {"actor_scale", actor.scale},
                                       {"actor_proportions", {actor.proportions.x(), actor.proportions.y(), actor.proportions.z()}}};
  if (realistic) session_truth["realistic_actor"] = RealisticActorJson(*realistic);
  if (realistic && !realistic->session.reference_session)
    session_truth["session_variation"] = SessionVariationJson(*realistic, actor.layout, options);
  WriteJson(options.out_dir / "truth" / "session.json", session_truth);

  for (std::size_t i = 0; i < takes.size(); ++i) {
    job.ThrowIfCancelled();
    WriteTake(options, actor, takes[i], clock);
    job.Report("write takes", 0.9 + 0.05 * static_cast<double>(i + 1) / static_cast<double>(takes.size()));
  }
  for (const auto& file : audio) {
    job.ThrowIfCancelled();
    io::WriteAudio(file.audio, options.out_dir / file.file, io::AudioEncoding::kPcm16);
    const std::string stem = fs::path(file.file).stem().string();
    io::WriteTextGrid(file.aligner_labels, options.out_dir / "labels" / (stem + ".TextGrid"));
  }
}

}  // namespace facecap::sim
