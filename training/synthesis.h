#pragma once
// Synthesis: from a time-aligned viseme sequence to component trajectories, FAPs and (through the
// inverse of the FAP map) marker positions, with a trained model.
//
// Unseen visemes: a class that had no training frames has no fitted target or dominance. Its
// segments are dropped from the sequence before evaluation, so the neighbouring segments'
// dominance functions carry the trajectory through that stretch (the coarticulation model's own
// interpolation); the dropped classes are reported. If nothing is left the trajectory is the PCA
// mean (the emotion's average face). Synthesis therefore never produces NaN.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/annotation.h"
#include "core/speech/espeak_frontend.h"
#include "core/speech/viseme_map.h"
#include "core/take.h"
#include "training/model.h"

namespace facecap::train {

// Where a synthesis's wall time went (bench/bench_synthesis.cpp reports it): the plan (segments
// prepared, territories), the pruning bounds (SynthesisRuns and the tile index), the tiles
// evaluated, and the FAPs from the scores. The *_cpu fields are the process's CPU seconds (every
// thread) over the same stage: on a shared machine the wall times carry other jobs' load.
struct SynthesisStageSeconds {
  double plan = 0, bounds = 0, evaluate = 0, faps = 0;
  double plan_cpu = 0, bounds_cpu = 0, evaluate_cpu = 0, faps_cpu = 0;
};

struct SynthesisResult {
  Eigen::MatrixXd scores;              // frames × K
  Eigen::MatrixXd faps;                // frames × 38 (FAPU), model.fap_ids order
  std::vector<std::string> unseen;     // classes dropped (see above), in first-seen order
  // faps = scores · pca.components + mean exactly (one model's synthesis, not a blend): the
  // markers can then be made from the K scores instead of the 38 FAPs (SynthesisMarkers).
  bool faps_from_scores = false;
  SynthesisStageSeconds seconds;       // Synthesize's stages (the first model's, for a blend)
};

// Component scores at the plan's times (times × K), with the unseen-class rule above.
Eigen::MatrixXd PredictScores(const Model& model, const UtterancePlan& plan);

// Synthesises frames 0 … frames−1 at model.fps. `segments` use model class indices. Throws Error
// when frames < 1 or a segment is malformed (core::CheckSegments).
SynthesisResult Synthesize(const Model& model, const std::vector<core::Segment>& segments, std::int64_t frames);

// Segments from a label tier. When every label is a class name of the model (a "visemes" tier)
// they are used directly; otherwise labels are phones of `phone_set` mapped through `map`.
// Empty labels, "_" and "sil" are silence. Throws Error naming the tier and the labels it cannot
// place.
std::vector<core::Segment> SegmentsFromTier(const Model& model, const core::LabelTier& tier, const core::VisemeMap& map,
                                            core::PhoneSet phone_set);

// Picks the tier to synthesise from: "visemes", else "phones", else "<speaker> - phones", else
// the only interval tier. Throws Error listing the tiers when none fits.
const core::LabelTier& SpeechTier(const core::Annotation& labels, const std::string& source);

// Speaks `text` with espeak-ng and builds the segments: `lead_s` of silence before and after the
// speech (the face starts and ends at rest), phones mapped with the espeak-sv phone set.
struct SpokenSequence {
  core::SpokenUtterance speech;        // espeak's audio and phones (speech time)
  double lead_s = 0.0;                 // speech starts at this take time
  std::vector<core::Segment> segments; // take time
  core::Annotation labels;             // words, phones and visemes tiers in take time
  std::int64_t frames = 0;
};
SpokenSequence SpeakText(const Model& model, const std::string& text, const core::SpeechOptions& speech,
                         const core::VisemeMap& map, double lead_s = 0.3);

// (1 − weight)·a + weight·b, the emotion blend of two syntheses of the same sequence. Throws
// Error for different sizes or a weight outside [0, 1].
Eigen::MatrixXd BlendFaps(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double weight);

// Emotion blending (`facecap synth --blend-model`, the studio's "blend with"): `segments`
// synthesised with both models and their FAPs blended, (1 − weight)·model + weight·other. The
// scores are `model`'s; `unseen` lists either model's unseen classes. Throws Error when the models
// differ in viseme classes or frame rate (the segments would not mean the same), or for a weight
// outside [0, 1].
SynthesisResult SynthesizeBlended(const Model& model, const Model& other, double weight,
                                  const std::vector<core::Segment>& segments, std::int64_t frames);
// "happy+sad": what a blend is called in file names and on screen.
std::string BlendName(const Model& model, const Model& other);

// Marker trajectories (frames × 3n floats as a Take holds them, head frame mm, the map's marker
// order) for synthesised FAPs.
// Throws Error when the model has no FAP map or no FAPU.
core::PointMatrix FapsToMarkers(const Model& model, const Eigen::MatrixXd& faps);
// The same markers for a synthesis, from its scores when result.faps_from_scores.
core::PointMatrix FapsToMarkers(const Model& model, const SynthesisResult& result);

}  // namespace facecap::train
