#include "training/synthesis_output.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/fap_sequence.h"
#include "core/memory.h"
#include "core/io/fap_file.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/options.h"
#include "core/parallel.h"

namespace facecap::train {

void WriteSynthesisFap(const Model& model, const Eigen::MatrixXd& faps, const std::string& name,
                       const std::filesystem::path& path) {
  io::WriteFap(io::UniformFapStream{name, model.fps, {"synthesised by facecap with the " + model.emotion + " model"},
                                    model.fap_ids, faps},
               path);
}

void WriteSynthesisCsv(const Model& model, const Eigen::MatrixXd& faps, const std::filesystem::path& path) {
  std::string text = "frame,time_s";
  for (int id : model.fap_ids) text += ",fap" + std::to_string(id);
  text += "\n";
  for (Eigen::Index f = 0; f < faps.rows(); ++f) {
    text += std::to_string(f) + "," + io::FormatDouble(static_cast<double>(f) / model.fps);
    for (Eigen::Index k = 0; k < faps.cols(); ++k) text += "," + io::FormatDouble(faps(f, k));
    text += "\n";
  }
  io::WriteFileAtomically(path, text);
}

namespace {

core::Take MarkerTake(const Model& model, core::PointMatrix markers) {
  const Eigen::Index frames = markers.rows();
  core::Take take(model.fap_map->marker_names, 0, model.fps);
  take.positions = std::move(markers);
  take.residuals.resize(frames, take.marker_count());
  core::AdviseHugePagesFor(take.residuals);
  take.residuals.setZero();
  // Advised before the fill like the residuals: fresh small pages cost ~11 µs each in a VM, and
  // an hour's masks and flags are 6 MB each.
  take.camera_masks.resize(frames, take.marker_count());
  core::AdviseHugePagesFor(take.camera_masks);
  take.camera_masks.setZero();
  take.flags.resize(frames, take.marker_count());
  core::AdviseHugePagesFor(take.flags);
  take.flags.setConstant(core::kMeasured);
  take.metadata["source"] = "facecap synth";
  take.metadata["emotion"] = model.emotion;
  return take;
}

}  // namespace

core::Take SynthesisMarkers(const Model& model, const Eigen::MatrixXd& faps) {
  return MarkerTake(model, FapsToMarkers(model, faps));
}

core::Take SynthesisMarkers(const Model& model, const SynthesisResult& result) {
  return MarkerTake(model, FapsToMarkers(model, result));
}

core::AudioTrack SynthesisAudio(const SpokenSequence& spoken) {
  const double rate = spoken.speech.rate_hz;
  const auto lead = static_cast<std::int64_t>(std::llround(spoken.lead_s * rate));
  const auto speech = static_cast<std::int64_t>(spoken.speech.audio.size());
  core::AudioTrack audio(1, 2 * lead + speech, rate);
  audio.samples.setZero();
  for (std::int64_t i = 0; i < speech; ++i) audio.samples(lead + i, 0) = spoken.speech.audio[static_cast<std::size_t>(i)];
  audio.channel_names = {"speech"};
  return audio;
}

void SetSegmentsFromLabels(SynthesisRequest& request, const std::filesystem::path& labels, core::PhoneSet phone_set) {
  if (!request.model) throw Error("synthesis: no model");
  const Model& model = *request.model;
  const core::Annotation annotation = io::ReadAnnotation(labels);
  request.segments = SegmentsFromTier(model, SpeechTier(annotation, labels.string()), request.visemes, phone_set);
  // The frames the labels cover; a tier that ends on a frame time (up to rounding) ends there.
  const double end_s = request.segments.back().end_s;
  if (!(end_s <= SynthesisRequest::kMaxSeconds))
    throw OptionsError("--labels " + labels.string() + ": the labels end at " + DescribeValue(end_s) +
                       " s; one utterance is at most " + DescribeValue(SynthesisRequest::kMaxSeconds) + " s");
  request.frames = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(end_s * model.fps - 1e-6)));
}

void SynthesisRequest::Check() const {
  CheckOption(std::isfinite(lead_s) && lead_s >= 0 && lead_s <= 60, "synthesis", "lead_s", lead_s,
              "must be between 0 and 60 s");
  CheckOption(blend_weight >= 0 && blend_weight <= 1, "synthesis", "blend_weight", blend_weight,
              "must be between 0 and 1");
  if (model)
    CheckOption(frames >= 0 && static_cast<double>(frames) <= kMaxSeconds * model->fps, "synthesis", "frames", frames,
                "must be at most " + DescribeValue(kMaxSeconds) + " s of frames (labels that long are not one utterance)");
}

SynthesisRun RunSynthesis(const SynthesisRequest& request) {
  if (!request.model) throw Error("synthesis: no model given");
  request.Check();
  if (request.text.empty() == request.segments.empty())
    throw Error("synthesis: give exactly one of a text or time-aligned segments");
  const Model& model = *request.model;
  SynthesisRun run;
  std::vector<core::Segment> segments = request.segments;
  run.frames = request.frames;
  if (!request.text.empty()) {
    run.spoken = SpeakText(model, request.text, core::SpeechOptions{}, request.visemes, request.lead_s);
    segments = run.spoken->segments;
    run.frames = run.spoken->frames;
    CheckOption(static_cast<double>(run.frames) <= SynthesisRequest::kMaxSeconds * model.fps, "synthesis", "text",
                DescribeValue(run.frames) + " frames", "is too long for one utterance; split it");
  }
  if (run.frames <= 0) throw Error("synthesis: the sequence covers no frame");
  if (request.blend_with) {
    run.result = SynthesizeBlended(model, *request.blend_with, request.blend_weight, segments, run.frames);
    run.name = BlendName(model, *request.blend_with);
  } else {
    run.result = Synthesize(model, segments, run.frames);
    run.name = model.emotion;
  }
  return run;
}

std::string FreshSynthesisStem(const std::filesystem::path& dir, const std::string& name) {
  for (int n = 1; n <= 10000; ++n) {
    const std::string stem = n == 1 ? name : name + "-" + std::to_string(n);
    bool taken = false;
    for (const char* extension : {".fap", ".c3d", ".trc", ".tsv", ".csv", ".wav", ".TextGrid"}) {
      std::error_code error;
      taken = taken || std::filesystem::exists(dir / (stem + extension), error);
    }
    if (!taken) return stem;
  }
  throw Error(dir.string() + ": " + name + " and 10000 numbered syntheses of it exist already; move some away");
}

SynthesisFiles SynthesisFiles::AllIn(const std::filesystem::path& dir, const std::string& stem, bool with_speech) {
  SynthesisFiles files;
  const std::string base = (dir / stem).string();
  files.fap = base + ".fap";
  files.markers = base + ".c3d";
  if (with_speech) {
    files.audio = base + ".wav";
    files.labels = base + ".TextGrid";
  }
  return files;
}

void WriteSynthesisFiles(const Model& model, const SynthesisRun& run, const SynthesisFiles& files) {
  if (!run.spoken && (!files.audio.empty() || !files.labels.empty()))
    throw Error("synthesis: audio and labels come from synthesising text (label files carry no audio)");
  for (const auto* path : {&files.fap, &files.csv, &files.markers, &files.audio, &files.labels})
    if (!path->empty() && path->has_parent_path()) std::filesystem::create_directories(path->parent_path());
  // The outputs are independent: written side by side (an hour's .fap and C3D are ~50 and ~100 MB).
  std::vector<std::function<void()>> writes;
  if (!files.fap.empty()) writes.emplace_back([&] { WriteSynthesisFap(model, run.result.faps, run.name, files.fap); });
  if (!files.csv.empty()) writes.emplace_back([&] { WriteSynthesisCsv(model, run.result.faps, files.csv); });
  if (!files.markers.empty()) writes.emplace_back([&] { io::WriteTake(SynthesisMarkers(model, run.result), files.markers); });
  if (!files.audio.empty()) writes.emplace_back([&] { io::WriteAudio(SynthesisAudio(*run.spoken), files.audio); });
  if (!files.labels.empty()) writes.emplace_back([&] { io::WriteAnnotation(run.spoken->labels, files.labels); });
  core::ParallelFor(writes.size(), core::HardwareThreads(), [&](std::size_t i) { writes[i](); });
}

}  // namespace facecap::train
