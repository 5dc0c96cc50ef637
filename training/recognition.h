#pragma once
// Emotion recognisability, an objective stand-in for the paper's listening test: a classifier
// learns the emotions from recorded FAP statistics (emotion_features.h) and labels
//  - recorded utterances of sentences it never saw (leave-one-sentence-out), and
//  - each model's synthesis of the held-out sentences (trained on the other sentences' recordings).
// As in the paper's test (neutral audio), every model speaks the same sentences with the same
// timing: the neutral recordings' labels when the corpus has neutral test utterances, else each
// emotion's own. Done twice: over every model's emotion, and over the paper's four categories
// (happy, angry, sad, neutral) with a classifier trained and tested on those four only.
// What this can and cannot stand in for: docs/model.md, "Recognisability".
#include <string>
#include <vector>

#include "prep/corpus_reader.h"
#include "training/emotion_features.h"
#include "training/evaluation.h"
#include "training/model.h"

namespace facecap::train {

// The paper's four answer categories, sorted.
const std::vector<std::string>& PaperFourEmotions();

struct RecognitionOptions {
  FeatureSet features = FeatureSet::Default();
};

// Throws Error when fewer than 2 of the models' emotions have recorded utterances in at least 2
// sentences, or the corpus has no test split to synthesise.
RecognitionResult RecogniseEmotions(const prep::Corpus& corpus, const std::vector<Model>& models,
                                    const RecognitionOptions& options = {});

// Leave-one-sentence-out on the recorded utterances of `emotions` only: the recorded table of a
// check. `features` and `utterances` are parallel. Throws as EmotionClassifier does.
RecognitionTable RecordedRecognition(const std::vector<const prep::CorpusUtterance*>& utterances,
                                     const std::vector<Eigen::VectorXd>& features, const std::vector<std::string>& emotions,
                                     int* sentences = nullptr);

}  // namespace facecap::train
