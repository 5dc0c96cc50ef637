#pragma once
// The espeak-ng phonetic front end: Swedish text → synthetic audio plus time-aligned phones and
// words. The simulator uses it as the actor's voice; its phones are what the viseme maps consume.
//
// Phone names are espeak-ng's Swedish mnemonics (see data/visemes/swedish25.json, phone set
// "espeak-sv") with three rewrites that espeak itself does not do:
//   * every pause ("_:", "_", "_!", and the silence before the first phone) is one "_" segment;
//   * espeak's retroflex s "s." is written "rs", so every retroflex is r-prefixed;
//   * retroflex merging (Swedish r + dental assimilation):
//       1. "R" followed by one of t d n s l becomes one segment rt rd rn rs rl spanning both
//          (bord: b u: R d → b u: rd). Inside a word always; across a word boundary (Swedish
//          sandhi, "har tänkt" → h A: rt E N k t) only when SpeechOptions::retroflex_across_words
//          is set, no pause lies between, and the first word keeps at least one phone. The merged
//          segment belongs to the dental's word, because the r is the sound that is absorbed.
//       2. Retroflexion spreads rightwards inside a word: a dental right after a retroflex also
//          becomes retroflex (först: f W s. t → f W rs rt; barns: b A: rn rs).
//     espeak drops the r in some words ("kort" → k O t, "klart" → k l A: t); those stay plain t,
//     as the audio has no r either.
#include <string>
#include <string_view>
#include <vector>

#include "core/annotation.h"

namespace facecap::core {

struct SpeechOptions {
  std::string voice = "sv";        // an espeak-ng voice name ("espeak-ng --voices" lists them)
  double words_per_minute = 160;   // espeak rate, [80, 450]; rounded to an integer
  double pitch = 50;               // espeak base pitch, [0, 100], 50 = the voice's normal
  double pitch_range = 50;         // espeak pitch range, [0, 100], 0 = monotone, 50 = normal
  int word_gap_10ms = 0;           // extra pause between words in units of 10 ms, [0, 1000]
  bool retroflex_across_words = true;  // apply retroflex rule 1 across word boundaries (sandhi)

  // Throws OptionsError naming the field and the rule it breaks.
  void Check() const;
};

struct SpokenPhone {
  std::string phone;  // espeak mnemonic after the rewrites above; "_" for pauses
  double start_s = 0.0;
  double end_s = 0.0;
  int word_index = -1;  // index into SpokenUtterance::words; -1 for pauses
};

struct SpokenUtterance {
  std::string text;      // the input text, unchanged
  double rate_hz = 0.0;  // audio sample rate (espeak-ng's, 22050)
  std::vector<float> audio;  // mono, in [-1, 1)
  // Contiguous cover of [0, audio.size() / rate_hz]: phones[0].start_s = 0, each end_s is the next
  // start_s, the last end_s is the audio's end; every phone has end_s > start_s. Boundaries fall
  // on whole samples.
  std::vector<SpokenPhone> phones;
  // One interval per word espeak spoke, in text order. label = the word's bytes of `text` (UTF-8,
  // punctuation excluded, as espeak delimits it); start/end = the first and last of its phones.
  // A word without phones gets a zero-length interval at espeak's word event time.
  std::vector<Interval> words;

  double duration_s() const { return rate_hz > 0 ? static_cast<double>(audio.size()) / rate_hz : 0.0; }
};

// espeak-ng is process-global and not thread-safe: every instance shares one engine, initialised
// on first construction, and Speak() calls are serialised by a process-wide mutex (concurrent
// callers wait). Output is deterministic: the same text and options give identical audio and
// phones whatever was spoken before. espeak-ng itself keeps synthesis state between utterances,
// so each Speak() synthesises in a short-lived fork()ed child of this process (~1 ms overhead),
// starting from the engine as initialised; the child never runs the parent's code beyond espeak.
class EspeakFrontEnd {
 public:
  // Throws Error with what to install or set when espeak-ng cannot start or its data folder
  // (espeak-ng-data, or $ESPEAK_DATA_PATH) is missing.
  explicit EspeakFrontEnd();

  // Synthesises `utf8_text` (plain text, not SSML). Throws OptionsError for bad options, Error for
  // text that is not valid UTF-8, and Error("espeak-ng has no voice …") before any synthesis when
  // options.voice is not installed.
  SpokenUtterance Speak(std::string_view utf8_text, const SpeechOptions& options);

  double rate_hz() const { return rate_hz_; }

 private:
  double rate_hz_ = 0.0;
};

}  // namespace facecap::core
