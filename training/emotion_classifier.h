#pragma once
// The objective stand-in for the paper's listening test (Beskow & Nordenberg): a classifier
// that tells the emotions apart from per-utterance statistics of FAP trajectories
// (emotion_features.h). Trained on recorded utterances, it labels synthesised ones;
// leave-one-sentence-out accuracy on the recorded ones says how separable the emotions are in the
// first place.
//
// The classifier is a regularised linear discriminant: features are standardised by their pooled
// within-class standard deviation, the pooled within-class covariance is shrunk towards its
// diagonal (Ledoit–Wolf intensity unless fixed), and a sample goes to the class whose mean is
// nearest in that metric. It has a closed form, so
// fitting is deterministic and needs no seed; with few utterances per emotion and a few hundred features
// the shrinkage is what keeps the covariance invertible.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "training/emotion_features.h"

namespace facecap::train {

// One fold of a grouped cross-validation: the samples tested and those trained on. No group
// (sentence) has samples on both sides.
struct GroupFold {
  std::string held_out;                 // the group tested
  std::vector<std::size_t> train, test;  // sample indices, ascending
};
// Leave-one-group-out folds, one per distinct group (sorted by name). Throws Error for fewer than
// 2 groups.
std::vector<GroupFold> LeaveOneGroupOutFolds(const std::vector<std::string>& groups);

struct ClassifierOptions {
  // Weight of the scaled identity in the shrunken covariance, in [0, 1]; unset = the Ledoit–Wolf
  // estimate from the training data. 1 gives the nearest class mean in standardised features
  // (each feature weighted by its within-class spread, correlations ignored).
  std::optional<double> shrinkage;
  // Throws OptionsError: shrinkage in [0, 1].
  void Check() const;
};

class EmotionClassifier {
 public:
  explicit EmotionClassifier(ClassifierOptions options = {});

  // Learns the classes (sorted by name) from `features[i]` labelled `labels[i]`. Classes get equal
  // priors: the test asks whether the motion shows the emotion, not how often it was recorded.
  // Throws Error for no samples, labels.size() != features.size(), unequal or empty feature
  // vectors, non-finite values, empty labels, fewer than 2 classes, or (shrinkage 0 only) a
  // singular covariance.
  void Fit(const std::vector<Eigen::VectorXd>& features, const std::vector<std::string>& labels);

  // The class with the highest discriminant score; ties go to the first class in classes().
  // Throws Error before Fit or for a feature vector of another size or with non-finite values.
  std::string Predict(const Eigen::VectorXd& features) const;
  // Linear discriminant score per class (classes() order): higher = nearer the class mean.
  Eigen::VectorXd Scores(const Eigen::VectorXd& features) const;

  // Accuracy of predicting each sample by a classifier fitted without its group (groups =
  // sentence ids, so no sentence is in both the training and the test side of a fold).
  // Throws Error for sizes that differ, fewer than 2 groups, or a fold whose training side has
  // fewer than 2 classes; otherwise as Fit. Does not change this classifier's fit.
  double LeaveOneGroupOutAccuracy(const std::vector<Eigen::VectorXd>& features, const std::vector<std::string>& labels,
                                  const std::vector<std::string>& groups) const;
  // The held-out prediction of every sample, in input order (for a confusion matrix).
  std::vector<std::string> LeaveOneGroupOutPredictions(const std::vector<Eigen::VectorXd>& features,
                                                       const std::vector<std::string>& labels,
                                                       const std::vector<std::string>& groups) const;

  bool fitted() const { return !classes_.empty(); }
  const std::vector<std::string>& classes() const { return classes_; }
  double shrinkage() const { return shrinkage_; }  // the intensity used by the last Fit
  // One line naming the features and the classifier, for reports.
  std::string Description() const;

 private:
  ClassifierOptions options_;
  std::vector<std::string> classes_;
  Eigen::VectorXd mean_, scale_;      // standardisation
  Eigen::MatrixXd weights_;           // p × classes: Σ⁻¹ μ_k
  Eigen::VectorXd offsets_;           // −½ μ_kᵀ Σ⁻¹ μ_k
  double shrinkage_ = 0.0;
  std::size_t samples_ = 0;
};

// Counts: rows = true label, columns = predicted label, both in `classes` order.
// Throws Error for sizes that differ or a label not in `classes`.
Eigen::MatrixXi ConfusionMatrix(const std::vector<std::string>& truth, const std::vector<std::string>& predicted,
                                const std::vector<std::string>& classes);

}  // namespace facecap::train
