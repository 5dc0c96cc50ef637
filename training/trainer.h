#pragma once
// Training per-emotion models from a corpus: frames → PCA → one Cohen-Massaro fit per component,
// the (emotion, component) fits spread over a thread pool. Deterministic: the validation split is
// seeded, every fit is single-threaded and independent of scheduling, so the same corpus and
// options give the same models bit for bit whatever the thread count.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/progress.h"
#include "prep/corpus_reader.h"
#include "training/model.h"

namespace facecap::train {

struct TrainOptions {
  PcaOptions pca;
  FitOptions fit;
  std::vector<std::string> emotions;   // empty = every emotion of the corpus
  // Share of each emotion's training sentences held out (by sentence) for early stopping; at
  // least one sentence. The corpus's test split is never touched by training.
  double validation_share = 0.15;
  std::uint64_t seed = 1;
  int threads = 0;                     // worker threads; 0 = hardware concurrency
  // Fit on every n-th usable frame of the training sentences (validation and evaluation always use
  // every frame). Speech trajectories are smooth at 60 Hz: 2 halves the work, and on simulated
  // sessions the held-out error changes by under 1 % (docs/model.md).
  int frame_stride = 2;
  // Fit (PCA and dominance model) on the training utterances with each one's own per-FAP mean
  // replaced by its emotion's mean: the take's resting offset and average intensity, which no
  // label-driven model can predict, are not absorbed into the targets. Off by default; on the
  // realistic actor it lowers the held-out RMSE by ~4 % (docs/model.md, "What the held-out error
  // is made of"). The model file is the same either way.
  bool remove_utterance_offsets = false;
  // Throws OptionsError naming the field: validation_share in (0, 0.5], threads >= 0, and the
  // frame_stride >= 1, and the pca/fit options' own rules.
  void Check() const;
};

struct TrainEvent {
  std::string emotion;
  int component = 0;
  int components = 0;
  IterationRecord record;
  bool finished = false;   // the component's fit is done (record = its kept iteration)
};
// Called from worker threads, serialised by the trainer.
using TrainProgress = std::function<void(const TrainEvent&)>;

// One emotion's frames prepared for training: usable rows and plans per utterance.
struct EmotionData {
  std::string emotion;
  std::vector<const prep::CorpusUtterance*> train, validation;
  std::vector<UtterancePlan> train_plans, validation_plans;
  std::int64_t filled_frames = 0, invalid_frames_excluded = 0;
};

// Splits the emotion's training utterances into fit and validation sets and builds the plans.
// A frame is used when all 38 FAPs are finite and no marker sample is flagged invalid; frames
// with filled samples are used and counted. Throws Error naming the emotion when the corpus has
// none of its utterances or fewer than 2 training sentences (one to fit, one to stop on).
EmotionData PrepareEmotion(const prep::Corpus& corpus, const std::string& emotion, const TrainOptions& options);

// The utterance's viseme rows as segments (class indices of the corpus).
std::vector<core::Segment> SegmentsOf(const prep::CorpusUtterance& u);
// Rows training and evaluation use: all 38 FAPs finite and no marker sample flagged invalid.
// Adds the used frames with a filled sample to `filled` and the excluded frames to `invalid`.
std::vector<std::int64_t> UsableRows(const prep::CorpusUtterance& u, std::size_t markers, std::int64_t& filled,
                                     std::int64_t& invalid);

// Frames × 38 FAPs of `rows` of an utterance.
Eigen::MatrixXd SelectRows(const Eigen::MatrixXd& faps, const std::vector<std::int64_t>& rows);

// Trains the requested emotions. Throws Error for an emotion the corpus lacks (listing those it
// has), and what PrepareEmotion throws; CancelledError when `job` is cancelled
// (checked between fits).
std::vector<Model> TrainModels(const prep::Corpus& corpus, const TrainOptions& options,
                               const TrainProgress& progress = {}, const JobControl* job = nullptr);

}  // namespace facecap::train
