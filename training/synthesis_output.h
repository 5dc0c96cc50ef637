#pragma once
// Synthesised utterances as files other tools read: an MPEG-4 .fap stream, CSV, marker
// trajectories as a core::Take (for C3D/TRC through the format registry) and the speech audio;
// and the one synthesis workflow `facecap synth`, the studio's training panel and the demo run
// (RunSynthesis, then WriteSynthesisFiles).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/audio_track.h"
#include "core/take.h"
#include "training/model.h"
#include "training/synthesis.h"

namespace facecap::train {

// MPEG-4 ASCII FAP file (core/io/fap_file.h): the model's 38 FAPs in every frame, named `name`.
void WriteSynthesisFap(const Model& model, const Eigen::MatrixXd& faps, const std::string& name,
                       const std::filesystem::path& path);

// `frame,time_s,fap3,…,fap60` as in the corpus CSV view (docs/corpus-format.md).
void WriteSynthesisCsv(const Model& model, const Eigen::MatrixXd& faps, const std::filesystem::path& path);

// The FAP map's facial markers in the head frame (FapsToMarkers), flagged measured, with
// metadata "source" = "facecap synth". Throws what FapsToMarkers throws.
core::Take SynthesisMarkers(const Model& model, const Eigen::MatrixXd& faps);
// The same for a synthesis (from its scores when it can: FapsToMarkers).
core::Take SynthesisMarkers(const Model& model, const SynthesisResult& result);

// espeak's mono speech with `lead_s` of silence before and after, to line up with the frames.
core::AudioTrack SynthesisAudio(const SpokenSequence& spoken);

// What to synthesise: Swedish text (espeak-ng gives its phones and timing) or time-aligned
// segments (from labels), with one model or a blend of two.
struct SynthesisRequest {
  const Model* model = nullptr;           // required
  const Model* blend_with = nullptr;      // emotion blending: (1 − blend_weight)·model + blend_weight·blend_with
  double blend_weight = 0.5;
  std::string text;                       // either text …
  std::vector<core::Segment> segments;    // … or segments covering `frames` frames
  std::int64_t frames = 0;
  core::VisemeMap visemes = core::VisemeMap::Default();
  double lead_s = 0.3;                    // text: silence before and after the speech (s)

  // One utterance is at most this long (frames and lead included): what a synthesis allocates is
  // bounded by it, whatever a label file or an option says. Two hours: the paper's whole corpus
  // (1 961 s) synthesises in one go; at 60 Hz that is 432 000 frames, ≈ 0.3 GB of FAPs.
  static constexpr double kMaxSeconds = 7200;
  // Throws OptionsError naming the field: lead_s finite in [0, 60], blend_weight in [0, 1],
  // frames at most kMaxSeconds of the model's frame rate.
  void Check() const;
};

struct SynthesisRun {
  SynthesisResult result;
  std::optional<SpokenSequence> spoken;   // with text: espeak's speech, labels and timing
  std::string name;                       // the model's emotion, or "happy+sad" for a blend
  std::int64_t frames = 0;
};

// The segments of a time-aligned label file (any format the registry reads; the "visemes",
// "phones" or "<speaker> - phones" tier, phones of `phone_set` or viseme class names) and the
// frames they cover, into request.segments and request.frames. Throws FormatError for the file,
// Error naming the file for a missing tier or unknown phones, OptionsError when the labels end
// past kMaxSeconds.
void SetSegmentsFromLabels(SynthesisRequest& request, const std::filesystem::path& labels, core::PhoneSet phone_set);

// Synthesises the request. Throws Error for a request without a model, with both or neither of
// text and segments, and what Synthesize/SynthesizeBlended/SpeakText throw.
SynthesisRun RunSynthesis(const SynthesisRequest& request);

// The files of one synthesis; empty paths are not written.
struct SynthesisFiles {
  std::filesystem::path fap, csv, markers, audio, labels;
  // <dir>/<stem>.fap, .c3d, .wav (text only) and .TextGrid (text only): what the studio and the
  // demo write.
  static SynthesisFiles AllIn(const std::filesystem::path& dir, const std::string& stem, bool with_speech);
};

// The first of `name`, `name`-2, `name`-3, … of which `dir` holds no synthesis file (.fap, .c3d,
// .trc, .tsv, .csv, .wav, .TextGrid): a new synthesis never overwrites an earlier one. Throws Error
// naming `dir` when 10 000 are taken.
std::string FreshSynthesisStem(const std::filesystem::path& dir, const std::string& name);

// Writes the files asked for (parent folders created; the .fap named after run.name), markers by
// extension (.c3d, .trc, .tsv). Throws Error for audio or labels of a synthesis without text
// (label files carry no audio), IoError/Error when a file cannot be written.
void WriteSynthesisFiles(const Model& model, const SynthesisRun& run, const SynthesisFiles& files);

}  // namespace facecap::train
