#include "training/recognition.h"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"
#include "training/emotion_classifier.h"
#include "training/synthesis.h"
#include "training/trainer.h"

namespace facecap::train {
namespace {

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// One model's synthesis of one held-out sentence, as features.
struct Synthesised {
  std::string emotion, sentence_id;
  Eigen::VectorXd features;
};

RecognitionCheck RunCheck(const std::string& name, const std::vector<std::string>& emotions,
                          const std::vector<const prep::CorpusUtterance*>& utterances,
                          const std::vector<Eigen::VectorXd>& features, const std::vector<Synthesised>& syntheses) {
  RecognitionCheck check;
  check.name = name;
  check.emotions = emotions;
  check.recorded = RecordedRecognition(utterances, features, emotions, &check.recorded_sentences);

  // The synthesised side's classifier never saw a synthesised sentence, in any emotion.
  std::set<std::string> held_out;
  for (const auto& s : syntheses)
    if (Contains(emotions, s.emotion)) held_out.insert(s.sentence_id);
  std::vector<Eigen::VectorXd> train_features;
  std::vector<std::string> train_labels;
  for (std::size_t i = 0; i < utterances.size(); ++i) {
    if (!Contains(emotions, utterances[i]->emotion) || held_out.count(utterances[i]->sentence_id)) continue;
    train_features.push_back(features[i]);
    train_labels.push_back(utterances[i]->emotion);
  }
  std::vector<std::string> truth, predicted;
  std::set<std::string> trained(train_labels.begin(), train_labels.end());
  if (trained.size() == emotions.size()) {
    EmotionClassifier classifier;
    classifier.Fit(train_features, train_labels);
    check.classifier = classifier.Description();
    check.classifier_utterances = static_cast<int>(train_features.size());
    for (const auto& s : syntheses) {
      if (!Contains(emotions, s.emotion)) continue;
      truth.push_back(s.emotion);
      predicted.push_back(classifier.Predict(s.features));
    }
  } else {
    check.classifier = "none: every sentence of some emotion is among the synthesised ones, so no classifier can be "
                       "trained without them";
  }
  check.synthesised = MakeRecognitionTable(truth, predicted, emotions, emotions);
  check.synthesised_sentences = static_cast<int>(held_out.size());
  return check;
}

}  // namespace

const std::vector<std::string>& PaperFourEmotions() {
  static const std::vector<std::string> four = {"angry", "happy", "neutral", "sad"};
  return four;
}

const RecognitionCheck* RecognitionResult::Find(const std::string& name) const {
  for (const auto& check : checks)
    if (check.name == name) return &check;
  return nullptr;
}

RecognitionTable RecordedRecognition(const std::vector<const prep::CorpusUtterance*>& utterances,
                                     const std::vector<Eigen::VectorXd>& features, const std::vector<std::string>& emotions,
                                     int* sentences) {
  if (utterances.size() != features.size())
    throw Error("recorded recognition: " + std::to_string(utterances.size()) + " utterances but " +
                std::to_string(features.size()) + " feature vectors");
  std::vector<Eigen::VectorXd> x;
  std::vector<std::string> labels, groups;
  for (std::size_t i = 0; i < utterances.size(); ++i) {
    if (!Contains(emotions, utterances[i]->emotion)) continue;
    x.push_back(features[i]);
    labels.push_back(utterances[i]->emotion);
    groups.push_back(utterances[i]->sentence_id);
  }
  if (sentences) *sentences = static_cast<int>(std::set<std::string>(groups.begin(), groups.end()).size());
  const std::vector<std::string> predicted = EmotionClassifier().LeaveOneGroupOutPredictions(x, labels, groups);
  return MakeRecognitionTable(labels, predicted, emotions, emotions);
}

RecognitionResult RecogniseEmotions(const prep::Corpus& corpus, const std::vector<Model>& models,
                                    const RecognitionOptions& options) {
  RecognitionResult result;
  result.features = options.features.Name();
  result.features_description = options.features.Description();

  // Every recorded utterance of the models' emotions, train and test split alike: the grouped
  // splits below, not the corpus's split, keep a sentence off the side it is tested on.
  std::vector<std::string> emotions;
  std::vector<const prep::CorpusUtterance*> utterances;
  std::vector<Eigen::VectorXd> features;
  for (const Model& model : models) {
    const auto recorded = corpus.Select(model.emotion, "");
    if (recorded.empty() || Contains(emotions, model.emotion)) continue;
    emotions.push_back(model.emotion);
    for (const auto* u : recorded) {
      utterances.push_back(u);
      features.push_back(EmotionFeatures(u->faps, corpus.fps, corpus.fap_ids, options.features));
    }
  }
  std::sort(emotions.begin(), emotions.end());
  const std::set<std::string> sentence_ids = [&] {
    std::set<std::string> ids;
    for (const auto* u : utterances) ids.insert(u->sentence_id);
    return ids;
  }();
  if (emotions.size() < 2 || sentence_ids.size() < 2)
    throw Error("emotion recognition needs recorded utterances of at least 2 of the models' emotions in at least 2 "
                "sentences; the corpus has " + std::to_string(emotions.size()) + " such emotions in " +
                std::to_string(sentence_ids.size()) + " sentences");

  // Every model speaks the same sentences with the same timing, as in the paper's test with
  // neutral audio: the neutral recordings' labels when there are any.
  result.timing = corpus.Select("neutral", "test").empty() ? "own" : "neutral";
  std::vector<Synthesised> syntheses;
  for (const Model& model : models) {
    if (!Contains(emotions, model.emotion)) continue;
    for (const auto* u : corpus.Select(result.timing == "neutral" ? "neutral" : model.emotion, "test")) {
      const SynthesisResult synthesis = Synthesize(model, SegmentsOf(*u), u->frames());
      syntheses.push_back(
          {model.emotion, u->sentence_id, EmotionFeatures(synthesis.faps, corpus.fps, corpus.fap_ids, options.features)});
    }
  }
  if (syntheses.empty()) throw Error("emotion recognition: the corpus has no test utterances to synthesise");

  result.checks.push_back(RunCheck("all", emotions, utterances, features, syntheses));
  const auto& four = PaperFourEmotions();
  if (std::all_of(four.begin(), four.end(), [&](const std::string& e) { return Contains(emotions, e); }))
    result.checks.push_back(RunCheck("paper4", four, utterances, features, syntheses));
  return result;
}

}  // namespace facecap::train
