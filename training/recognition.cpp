#include "training/recognition.h"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"
#include "training/emotion_classifier.h"
#include "training/synthesis.h"
#include "training/trainer.h"

namespace facecap::train {

RecognitionResult RecogniseEmotions(const prep::Corpus& corpus, const std::vector<Model>& models) {
  // The classifier learns from recorded test-split utterances: no synthesis model trained on them.
  std::vector<Eigen::VectorXd> features;
  std::vector<std::string> labels, groups;
  std::vector<std::string> emotions;
  for (const Model& model : models) {
    const auto test = corpus.Select(model.emotion, "test");
    if (test.empty()) continue;
    emotions.push_back(model.emotion);
    for (const auto* u : test) {
      features.push_back(EmotionFeatures(u->faps, corpus.fps));
      labels.push_back(u->emotion);
      groups.push_back(u->sentence_id);
    }
  }
  if (emotions.size() < 2)
    throw Error("emotion recognition needs test utterances of at least 2 of the models' emotions");
  std::sort(emotions.begin(), emotions.end());
  EmotionClassifier classifier;
  RecognitionResult result;
  result.emotions = emotions;
  std::set<std::string> sentence_set(groups.begin(), groups.end());
  result.recorded_accuracy = sentence_set.size() >= 2 ? classifier.LeaveOneGroupOutAccuracy(features, labels, groups) : 0.0;
  classifier.Fit(features, labels);
  result.classifier = classifier.Description();

  // Every model speaks the same sentences with the same timing, as in the paper's test with
  // neutral audio: the neutral recordings' labels when there are any.
  const std::string timing = corpus.Select("neutral", "test").empty() ? std::string() : "neutral";
  std::vector<std::string> truth, predicted;
  for (const Model& model : models) {
    if (std::find(emotions.begin(), emotions.end(), model.emotion) == emotions.end()) continue;
    for (const auto* u : corpus.Select(timing.empty() ? model.emotion : timing, "test")) {
      const auto segments = SegmentsOf(*u);
      const SynthesisResult synthesis = Synthesize(model, segments, u->frames());
      truth.push_back(model.emotion);
      predicted.push_back(classifier.Predict(EmotionFeatures(synthesis.faps, corpus.fps)));
    }
  }
  result.confusion = ConfusionMatrix(truth, predicted, emotions);
  std::int64_t right = 0;
  for (Eigen::Index i = 0; i < result.confusion.rows(); ++i) right += result.confusion(i, i);
  result.synthesised_accuracy = truth.empty() ? 0.0 : static_cast<double>(right) / static_cast<double>(truth.size());
  return result;
}

}  // namespace facecap::train
