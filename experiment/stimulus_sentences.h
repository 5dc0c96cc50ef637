#pragma once
// What every stimulus of one sentence shares, as in the paper's test: one timing (the phones of
// the sentence's neutral utterance) and one sound (that utterance's speech), so the emotions'
// videos differ only in the face. A sentence of the corpus takes both from its neutral recording
// (the corpus's labels, the take's prep-cut audio.wav, the session's speech channel); a new text
// from espeak-ng's neutral voice, as `facecap synth --text` speaks it.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/articulation/cohen_massaro.h"
#include "core/audio_track.h"
#include "experiment/experiment_design.h"
#include "prep/corpus_reader.h"
#include "training/model.h"

namespace facecap::experiment {

struct TimedSentence {
  SentenceSource source;
  std::vector<core::Segment> segments;  // corpus viseme classes, seconds from the first frame
  std::int64_t frames = 0;              // at the models' frame rate
  core::AudioTrack speech;              // mono, sample 0 at frame 0
};

// The neutral utterance of `sentence_id` (test split first, then train; the lowest take id):
// its visemes, frame count and the speech channel of session/takes/<take>/audio.wav. Throws Error
// naming the corpus and the neutral sentences it has when there is none, naming the file when
// the take's audio is missing (prep's sync stage writes it) or lacks the session's speech channel.
TimedSentence SentenceFromCorpus(const prep::Corpus& corpus, const std::filesystem::path& session,
                                 const std::string& sentence_id);

// `text` spoken by espeak-ng (train::SpeakText with `model`'s classes and rate, 0.3 s of silence
// either side) with its audio. Throws what SpeakText throws.
TimedSentence SentenceFromText(const train::Model& model, const std::string& text, const std::string& id);

}  // namespace facecap::experiment
