#pragma once
// Emotion recognisability of synthesised speech, an objective stand-in for the paper's listening
// test: a classifier learns the emotions from recorded FAP statistics of utterances no synthesis
// model trained on (the corpus's test split), then labels utterances each model synthesises.
// As in the paper's test (neutral audio), every model speaks the same sentences with the same
// timing: the neutral recordings' labels when the corpus has neutral test utterances, else each
// emotion's own.
#include <vector>

#include "prep/corpus_reader.h"
#include "training/evaluation.h"
#include "training/model.h"

namespace facecap::train {

// Throws Error when fewer than 2 emotions have test utterances.
RecognitionResult RecogniseEmotions(const prep::Corpus& corpus, const std::vector<Model>& models);

}  // namespace facecap::train
