#pragma once
// Evaluation of trained models on the corpus's test split (sentences no model saw), against
// baselines, and the emotion-recognisability check. Plots and the HTML report are in report.h.
//
// Methods, all predicting the 38 FAPs of each test utterance from its viseme labels:
//   "cohen-massaro"      the emotion's trained model
//   "piecewise-constant" baseline (a): each frame gets its segment's viseme target, no
//                        coarticulation (targets = per-class mean FAPs of the training frames)
//   "linear"             baseline (b): linear interpolation between segment-centre targets
//   "neutral-model"      baseline (c): the neutral model applied to this emotion's test sentences
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "prep/corpus_reader.h"
#include "training/model.h"
#include "training/recognition_table.h"

namespace facecap::train {

struct MethodScores {
  std::string method;
  double rmse_fapu = 0.0;                    // over all 38 FAPs and all test frames
  // Utterance-centred ("dynamic") RMSE: the same with each test utterance's per-FAP mean residual
  // removed — the error in the movement, without the per-take offsets no label-driven model can
  // predict (training/error_decomposition.h; docs/model.md).
  double dynamic_rmse_fapu = 0.0;
  double lip_rmse_mm = 0.0;                  // 3D distance RMS over the lip markers (NaN when unknown)
  std::vector<double> component_correlation; // Pearson r per PCA component of the emotion's model
  std::vector<double> fap_correlation;       // Pearson r per FAP (NaN for a constant FAP)
};

// One test utterance's measured and predicted FAPs, for the trajectory plots.
struct TrajectoryExample {
  std::string utterance;
  double fps = 0.0;
  std::vector<int> fap_ids;                   // which columns are plotted (a few informative FAPs)
  Eigen::MatrixXd measured;                   // frames × fap_ids.size()
  Eigen::MatrixXd predicted;                  // the model's, same shape
  Eigen::MatrixXd baseline;                   // piecewise-constant, same shape
};

// Every test utterance's measured and predicted FAPs (for error analyses against the truth).
struct HeldOutPredictions {
  std::vector<std::string> utterances;               // test utterance ids
  std::vector<std::vector<std::int64_t>> rows;       // per utterance, its usable frames
  std::vector<Eigen::MatrixXd> measured;             // per utterance, rows × 38
  std::vector<std::vector<Eigen::MatrixXd>> predicted;  // per method (EmotionEvaluation::methods order), per utterance
};

struct EmotionEvaluation {
  std::string emotion;
  int test_utterances = 0;
  std::int64_t test_frames = 0;
  std::vector<MethodScores> methods;          // cohen-massaro first, then the baselines
  std::vector<double> explained_variance_ratio;  // the model's full PCA curve (38 values)
  int components = 0;                          // K kept
  std::vector<std::vector<IterationRecord>> training_curves;  // per component
  std::vector<int> best_iterations;            // per component
  std::vector<TrajectoryExample> examples;     // up to 2 test utterances
  HeldOutPredictions held_out;                 // filled with EvalOptions::keep_predictions only
  const MethodScores* Find(const std::string& method) const;
};

// One category set of the recognisability check: a classifier trained and tested on these
// emotions only (the paper's four are a four-way classifier, not a collapse of seven-way answers).
struct RecognitionCheck {
  std::string name;                  // "all" (every model's emotion) or "paper4" (happy, angry, sad, neutral)
  std::vector<std::string> emotions; // rows and columns, sorted
  // Recorded: leave-one-sentence-out over every recorded utterance of these emotions (train and
  // test split): each classified by a classifier that never saw its sentence in any emotion.
  RecognitionTable recorded;
  int recorded_sentences = 0;        // folds
  // Synthesised: each model's synthesis of the held-out sentences, classified by a classifier
  // trained on the recorded utterances of the other sentences (none of the synthesised ones).
  RecognitionTable synthesised;
  int synthesised_sentences = 0;
  int classifier_utterances = 0;     // the synthesised side's training set
  std::string classifier;            // that classifier, fitted (one line)
};

struct RecognitionResult {
  std::string features;              // FeatureSet::Name()
  std::string features_description;
  std::string timing;                // whose labels every model speaks: "neutral" or "own"
  std::vector<RecognitionCheck> checks;  // "all" first, then "paper4" when the models have the four
  const RecognitionCheck* Find(const std::string& name) const;
};

struct Evaluation {
  std::string corpus;
  std::vector<EmotionEvaluation> emotions;
  std::optional<RecognitionResult> recognition;
  nlohmann::ordered_json ToJson() const;
};

struct EvalOptions {
  // Test visemes the model never saw in training: an error (false) or synthesised with the
  // documented fallback (synthesis.h) and reported (true).
  bool allow_unseen_visemes = false;
  bool recognition = true;                     // run the emotion-recognisability check
  bool keep_predictions = false;               // fill EmotionEvaluation::held_out
};

// Evaluates every model on its emotion's test utterances. Throws Error when a model's emotion has
// no test utterances in the corpus, when the models and corpus disagree (frame rate, viseme
// classes), or for unseen test visemes unless allowed.
Evaluation Evaluate(const prep::Corpus& corpus, const std::vector<Model>& models, const EvalOptions& options = {});

}  // namespace facecap::train
