#pragma once
// Splitting a held-out error into the parts a label-driven model can and cannot predict
// (docs/model.md, "What the held-out error is made of").
//
// Every function takes the test utterances one matrix each (frames × FAPs, FAPU); `predicted`
// and `reference` must have the same shapes, utterance by utterance (Error otherwise).
//
// - Pooled RMSE: the plain figure, over every value of every utterance.
// - Utterance-centred ("dynamic") RMSE: per utterance and FAP, the mean of the residual
//   (predicted − reference) over that utterance's frames is removed before pooling. Equivalently,
//   prediction and reference are each centred on their own per-utterance mean. What is left is the
//   error in how the face moves within the utterance; what is removed is a constant offset per
//   utterance and FAP — the face's resting posture of that take, the emotion's average intensity —
//   which no model that sees only the viseme labels can know in advance.
// - Bands: the residual after centring split by a zero-phase Gaussian low-pass into its slow part
//   (below ~cutoff: the emotion envelope, drift, breathing) and the speech band (the rest).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/articulation/cohen_massaro.h"
#include "prep/corpus_reader.h"

namespace facecap::train {

double PooledRmse(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference);

double UtteranceCentredRmse(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference);

// Root-mean-square of each part of the residual, pooled over every value (FAPU). The offset part
// is orthogonal to the other two, so total² = offset² + (slow + speech)²; slow and speech overlap
// a little (a Gaussian is not a brick-wall filter), reported as they are.
struct ErrorBands {
  double total = 0.0;   // the pooled RMSE
  double offset = 0.0;  // per-utterance, per-FAP mean of the residual
  double centred = 0.0; // the utterance-centred RMSE (slow and speech together)
  double slow = 0.0;    // centred residual below the cutoff
  double speech = 0.0;  // centred residual above it
};

// `times_s`: per utterance, the time of each row (s; rows may skip unusable frames).
// `cutoff_hz` > 0: the frequency where the low-pass passes half the amplitude.
ErrorBands SplitErrorBands(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference,
                           const std::vector<std::vector<double>>& times_s, double cutoff_hz = 1.0);

// Zero-phase Gaussian smoothing of each column over (possibly uneven) times, the weights
// renormalised at the ends and across gaps. Its gain is exp(−(2πfσ)²/2), ½ at `cutoff_hz`.
Eigen::MatrixXd GaussianLowPass(const Eigen::MatrixXd& x, const std::vector<double>& times_s, double cutoff_hz);

// Moves every viseme boundary inside each utterance by `shift_s` (negative: earlier), keeping
// the first start and the last end where they are; a boundary is kept inside its neighbours (a
// segment shrinks to zero length, never reverses). For measuring whether the movements lead the
// labels: retrain and evaluate on the shifted corpus (docs/model.md).
void ShiftVisemeBoundaries(prep::Corpus& corpus, double shift_s);

// Moves each training utterance's FAPs so that its per-FAP mean over its usable frames (UsableRows)
// is its emotion's mean over all usable training frames: the take's own offset (resting posture,
// average intensity) removed, the emotion's level kept. Test utterances are not touched.
// TrainOptions::remove_utterance_offsets trains on such a copy (docs/model.md).
void RemoveTrainingUtteranceOffsets(prep::Corpus& corpus);

}  // namespace facecap::train
