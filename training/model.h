#pragma once
// A trained expressive visual-speech model for one emotion: the PCA of its FAPs and a
// Cohen-Massaro coarticulation model per component. Stored as versioned JSON
// (docs/model-format.md), validated on load.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/articulation/cohen_massaro.h"
#include "core/mpeg4/fapu.h"
#include "prep/corpus_reader.h"
#include "training/coarticulation_fit.h"
#include "training/pca.h"

namespace facecap::train {

inline constexpr const char* kModelFormat = "facecap-model";
inline constexpr int kModelVersion = 1;

// Utterance edges: the silence before the first and after the last speech segment of an utterance
// get classes of their own, appended after the corpus's viseme classes. A face at the start of a
// take is not the face at its end (the actor settles into an emotion's posture while speaking and
// holds it), and one shared silence target would have to average the two.
inline constexpr const char* kLeadingSilence = "sil:leading";
inline constexpr const char* kTrailingSilence = "sil:trailing";
std::vector<std::string> WithEdgeClasses(std::vector<std::string> classes);
// The leading run of `silence` segments becomes `leading`, the trailing run `trailing`; an
// utterance that is all silence stays as it is.
std::vector<core::Segment> MarkEdges(std::vector<core::Segment> segments, int silence, int leading, int trailing);

struct ComponentModel {
  core::CohenMassaroParameters coarticulation;  // one entry per viseme class
  std::vector<std::int64_t> frames_per_class;   // training frames per class; 0 = never seen
  std::vector<IterationRecord> curve;           // train and held-out RMSE (score units) per iteration
  int best_iteration = 0;
  int iterations = 0;
  std::string stop_reason;
  double seconds = 0.0;
  bool Fitted(int v) const { return frames_per_class[static_cast<std::size_t>(v)] > 0; }
};

struct TrainingSummary {
  std::string corpus;                      // file the model was trained on
  std::vector<std::string> train_utterances, validation_utterances;
  std::int64_t train_frames = 0, filled_frames = 0, invalid_frames_excluded = 0;
  double train_rmse_fapu = 0.0;            // FAP-space RMSE over all 38 FAPs at the kept parameters
  double validation_rmse_fapu = 0.0;
  double seconds = 0.0;
  std::uint64_t seed = 0;
};

struct Model {
  std::string emotion;
  double fps = 0.0;
  std::vector<int> fap_ids;                 // 38, the column order of FAP vectors
  std::optional<core::Fapu> fapu;
  Pca pca;
  std::vector<std::string> visemes;         // class names, silence first
  std::vector<ComponentModel> components;   // pca.count() entries
  std::optional<prep::CorpusFapMap> fap_map;  // for marker output; from the corpus
  TrainingSummary training;

  int class_count() const { return static_cast<int>(visemes.size()); }
  int ClassIndex(const std::string& name) const;  // −1 when unknown
  // Classes fitted in every component (the ones synthesis can use).
  bool ClassFitted(int v) const;
  // Segments in corpus classes as this model sees them (MarkEdges when it has edge classes).
  std::vector<core::Segment> Prepare(std::vector<core::Segment> segments) const;
  // The corpus classes the model was trained on (visemes without the edge classes).
  int corpus_class_count() const;
};

// JSON text of the model (docs/model-format.md).
std::string ModelToJson(const Model& model);
// Parses and validates; `source` names the file in errors. Throws FormatError(source, line, …)
// for malformed JSON and FormatError naming the key path (e.g. "coarticulation.components[3].theta[5]")
// for a wrong format name, another version, missing keys, wrong sizes or invalid values.
Model ModelFromJson(const std::string& text, const std::string& source);
// Atomic write (temporary file + rename); IoError on failure.
void SaveModel(const Model& model, const std::filesystem::path& path);
Model LoadModel(const std::filesystem::path& path);

}  // namespace facecap::train
