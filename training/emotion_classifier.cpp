#include "training/emotion_classifier.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <Eigen/Cholesky>

#include "core/error.h"
#include "core/options.h"

namespace facecap::train {
namespace {

bool AllFinite(const Eigen::VectorXd& v) { return v.allFinite(); }

// Ledoit–Wolf shrinkage intensity towards mu·I for the covariance of the rows of `x` (centred
// residuals, n × p), as in Ledoit & Wolf (2004) and scikit-learn's ledoit_wolf_shrinkage.
double LedoitWolf(const Eigen::MatrixXd& x) {
  const double n = static_cast<double>(x.rows()), p = static_cast<double>(x.cols());
  const Eigen::MatrixXd s = x.transpose() * x / n;
  const double mu = s.trace() / p;
  // delta: distance of S from the target; beta: how noisy S is as an estimate.
  const double delta = ((s - mu * Eigen::MatrixXd::Identity(x.cols(), x.cols())).squaredNorm()) / p;
  double beta = 0.0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const double norm2 = x.row(i).squaredNorm();
    beta += norm2 * norm2;
  }
  beta = (beta / n - s.squaredNorm()) / (n * p);
  if (!(delta > 0)) return 1.0;  // S already equals the target (or is zero)
  return std::clamp(beta / delta, 0.0, 1.0);
}

void CheckSameSize(std::size_t a, std::size_t b, const char* what_a, const char* what_b) {
  if (a != b) {
    throw Error("emotion classifier: " + std::string(what_a) + " has " + std::to_string(a) + " entries but " +
                what_b + " has " + std::to_string(b) + "; give one per utterance");
  }
}

}  // namespace

std::vector<GroupFold> LeaveOneGroupOutFolds(const std::vector<std::string>& groups) {
  std::vector<std::string> unique = groups;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  if (unique.size() < 2) {
    throw Error("emotion classifier: leave-one-group-out needs at least 2 groups (sentences), got " +
                std::to_string(unique.size()));
  }
  std::vector<GroupFold> folds;
  for (const std::string& held_out : unique) {
    GroupFold fold;
    fold.held_out = held_out;
    for (std::size_t i = 0; i < groups.size(); ++i) (groups[i] == held_out ? fold.test : fold.train).push_back(i);
    folds.push_back(std::move(fold));
  }
  return folds;
}

void ClassifierOptions::Check() const {
  if (shrinkage) {
    CheckOption(*shrinkage >= 0.0 && *shrinkage <= 1.0, "ClassifierOptions", "shrinkage", *shrinkage,
                "must be in [0, 1]");
  }
}

EmotionClassifier::EmotionClassifier(ClassifierOptions options) : options_(options) { options_.Check(); }

void EmotionClassifier::Fit(const std::vector<Eigen::VectorXd>& features, const std::vector<std::string>& labels) {
  if (features.empty()) throw Error("emotion classifier: no training samples");
  CheckSameSize(labels.size(), features.size(), "labels", "features");
  const Eigen::Index p = features.front().size();
  if (p == 0) throw Error("emotion classifier: feature vectors are empty");
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (features[i].size() != p) {
      throw Error("emotion classifier: sample " + std::to_string(i) + " has " + std::to_string(features[i].size()) +
                  " features but sample 0 has " + std::to_string(p) + "; every sample needs the same features");
    }
    if (!AllFinite(features[i])) throw Error("emotion classifier: sample " + std::to_string(i) + " has non-finite features");
    if (labels[i].empty()) throw Error("emotion classifier: sample " + std::to_string(i) + " has an empty label");
    index.emplace(labels[i], 0);
  }
  if (index.size() < 2) {
    throw Error("emotion classifier: the training samples have " + std::to_string(index.size()) +
                " class ('" + labels.front() + "'); at least 2 classes are needed to tell apart");
  }
  std::vector<std::string> classes;
  for (auto& [name, k] : index) {
    k = static_cast<int>(classes.size());
    classes.push_back(name);
  }
  const auto n = static_cast<Eigen::Index>(features.size());
  const auto k_count = static_cast<Eigen::Index>(classes.size());

  Eigen::MatrixXd x(n, p);
  for (Eigen::Index i = 0; i < n; ++i) x.row(i) = features[static_cast<std::size_t>(i)].transpose();
  std::vector<int> y(static_cast<std::size_t>(n));
  Eigen::VectorXd count = Eigen::VectorXd::Zero(k_count);
  Eigen::MatrixXd raw_mean = Eigen::MatrixXd::Zero(p, k_count);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int k = index.at(labels[static_cast<std::size_t>(i)]);
    y[static_cast<std::size_t>(i)] = k;
    raw_mean.col(k) += x.row(i).transpose();
    count[k] += 1.0;
  }
  for (Eigen::Index k = 0; k < k_count; ++k) raw_mean.col(k) /= count[k];

  // Standardise by the pooled within-class standard deviation, so FAPs with large ranges do not
  // drown the others and the pooled covariance has a unit diagonal: shrinking it towards a scaled
  // identity then shrinks towards its own diagonal (shrinking the total-variance-standardised
  // covariance instead would inflate exactly the features that separate the classes). Features
  // without within-class spread fall back to the overall spread, constant ones to 1.
  const Eigen::VectorXd mean = x.colwise().mean().transpose();
  Eigen::VectorXd scale(p);
  for (Eigen::Index j = 0; j < p; ++j) {
    double within = 0.0, total = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      within += std::pow(x(i, j) - raw_mean(j, y[static_cast<std::size_t>(i)]), 2);
      total += std::pow(x(i, j) - mean[j], 2);
    }
    within = std::sqrt(within / static_cast<double>(n)), total = std::sqrt(total / static_cast<double>(n));
    const double tiny = 1e-12 * (1.0 + std::abs(mean[j]));
    scale[j] = within > tiny ? within : total > tiny ? total : 1.0;
  }
  const Eigen::MatrixXd z = (x.rowwise() - mean.transpose()).array().rowwise() / scale.transpose().array();
  const Eigen::MatrixXd class_mean = (raw_mean.colwise() - mean).array().colwise() / scale.array();
  Eigen::MatrixXd residual(n, p);
  for (Eigen::Index i = 0; i < n; ++i) residual.row(i) = z.row(i) - class_mean.col(y[static_cast<std::size_t>(i)]).transpose();

  const Eigen::MatrixXd pooled = residual.transpose() * residual / static_cast<double>(n);
  const double mu = pooled.trace() / static_cast<double>(p);
  // The estimate gets a tiny floor so that features constant within every class (zero rows of the
  // pooled covariance) never make an unset shrinkage fail as singular.
  double lambda = options_.shrinkage ? *options_.shrinkage : std::max(1e-6, LedoitWolf(residual));
  Eigen::MatrixXd sigma;
  if (!(mu > 1e-12)) {
    // Every sample sits on its class mean (e.g. one sample per class): no spread to learn a metric
    // from, so the metric is the standardised Euclidean one.
    sigma = Eigen::MatrixXd::Identity(p, p);
    lambda = 1.0;
  } else {
    sigma = (1.0 - lambda) * pooled + lambda * mu * Eigen::MatrixXd::Identity(p, p);
  }
  Eigen::LLT<Eigen::MatrixXd> llt(sigma);
  // The squared ratio of Cholesky pivots bounds the condition number; past 1e10 the metric would
  // be rounding noise in the directions the samples do not span.
  const Eigen::VectorXd pivots = llt.matrixLLT().diagonal();
  if (llt.info() != Eigen::Success || !(pivots.minCoeff() > 1e-5 * pivots.maxCoeff())) {
    throw Error("emotion classifier: the pooled covariance of " + std::to_string(n) + " samples × " +
                std::to_string(p) + " features is singular; use shrinkage > 0 (or leave it unset)");
  }
  weights_ = llt.solve(class_mean);
  offsets_.resize(k_count);
  for (Eigen::Index k = 0; k < k_count; ++k) offsets_[k] = -0.5 * class_mean.col(k).dot(weights_.col(k));
  classes_ = std::move(classes);
  mean_ = mean;
  scale_ = std::move(scale);
  shrinkage_ = lambda;
  samples_ = features.size();
}

Eigen::VectorXd EmotionClassifier::Scores(const Eigen::VectorXd& features) const {
  if (!fitted()) throw Error("emotion classifier: Predict before Fit; fit it on labelled utterances first");
  if (features.size() != mean_.size()) {
    throw Error("emotion classifier: the sample has " + std::to_string(features.size()) + " features but the model " +
                std::to_string(mean_.size()));
  }
  if (!AllFinite(features)) throw Error("emotion classifier: the sample has non-finite features");
  const Eigen::VectorXd z = (features - mean_).cwiseQuotient(scale_);
  return weights_.transpose() * z + offsets_;
}

std::string EmotionClassifier::Predict(const Eigen::VectorXd& features) const {
  const Eigen::VectorXd scores = Scores(features);
  Eigen::Index best = 0;
  for (Eigen::Index k = 1; k < scores.size(); ++k) {
    if (scores[k] > scores[best]) best = k;  // strict: ties keep the earlier class
  }
  return classes_[static_cast<std::size_t>(best)];
}

std::vector<std::string> EmotionClassifier::LeaveOneGroupOutPredictions(const std::vector<Eigen::VectorXd>& features,
                                                                        const std::vector<std::string>& labels,
                                                                        const std::vector<std::string>& groups) const {
  CheckSameSize(labels.size(), features.size(), "labels", "features");
  CheckSameSize(groups.size(), features.size(), "groups", "features");
  std::vector<std::string> predicted(features.size());
  for (const GroupFold& fold : LeaveOneGroupOutFolds(groups)) {
    std::vector<Eigen::VectorXd> train_features;
    std::vector<std::string> train_labels;
    for (std::size_t i : fold.train) {
      train_features.push_back(features[i]);
      train_labels.push_back(labels[i]);
    }
    std::vector<std::string> present = train_labels;
    std::sort(present.begin(), present.end());
    present.erase(std::unique(present.begin(), present.end()), present.end());
    if (present.size() < 2) {
      throw Error("emotion classifier: without group '" + fold.held_out + "' the training side has " +
                  std::to_string(present.size()) + " class; every fold needs at least 2 classes");
    }
    EmotionClassifier model(options_);
    model.Fit(train_features, train_labels);
    for (std::size_t i : fold.test) predicted[i] = model.Predict(features[i]);
  }
  return predicted;
}

double EmotionClassifier::LeaveOneGroupOutAccuracy(const std::vector<Eigen::VectorXd>& features,
                                                   const std::vector<std::string>& labels,
                                                   const std::vector<std::string>& groups) const {
  const std::vector<std::string> predicted = LeaveOneGroupOutPredictions(features, labels, groups);
  std::size_t correct = 0;
  for (std::size_t i = 0; i < predicted.size(); ++i) correct += predicted[i] == labels[i] ? 1 : 0;
  return static_cast<double>(correct) / static_cast<double>(predicted.size());
}

std::string EmotionClassifier::Description() const {
  std::string text =
      "linear discriminant on features standardised by their within-class spread (nearest class mean, equal priors) "
      "with the pooled covariance shrunk towards its diagonal";
  char buffer[96];
  if (fitted()) {
    std::snprintf(buffer, sizeof buffer, " (%s shrinkage %.3f; %zu samples, %zu classes)",
                  options_.shrinkage ? "fixed" : "Ledoit-Wolf", shrinkage_, samples_, classes_.size());
    text += buffer;
  }
  return text;
}

Eigen::MatrixXi ConfusionMatrix(const std::vector<std::string>& truth, const std::vector<std::string>& predicted,
                                const std::vector<std::string>& classes) {
  if (truth.size() != predicted.size()) {
    throw Error("confusion matrix: " + std::to_string(truth.size()) + " true labels but " +
                std::to_string(predicted.size()) + " predictions");
  }
  std::map<std::string, int> index;
  for (std::size_t k = 0; k < classes.size(); ++k) {
    if (!index.emplace(classes[k], static_cast<int>(k)).second) {
      throw Error("confusion matrix: class '" + classes[k] + "' is listed twice");
    }
  }
  auto find = [&](const std::string& label, const char* side) {
    const auto it = index.find(label);
    if (it == index.end()) {
      throw Error("confusion matrix: " + std::string(side) + " label '" + label + "' is not one of the " +
                  std::to_string(classes.size()) + " classes");
    }
    return it->second;
  };
  const auto k_count = static_cast<Eigen::Index>(classes.size());
  Eigen::MatrixXi confusion = Eigen::MatrixXi::Zero(k_count, k_count);
  for (std::size_t i = 0; i < truth.size(); ++i) confusion(find(truth[i], "true"), find(predicted[i], "predicted")) += 1;
  return confusion;
}

}  // namespace facecap::train
