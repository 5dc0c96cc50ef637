#pragma once
// A synthesised utterance as a take the 3D view, the timeline and the video export can show:
// the synthesised face (head frame, the model's FAP-map markers, with the session layout's roles
// so the surface is drawn over it) and, when the corpus has a recorded take of the same sentence,
// that take's head-frame markers beside it with a surface of their own (prefixed "rec:", moved `offset_mm` along the head
// frame's x axis), shifted so both start speaking on the same frame. Plain data, no Qt widgets:
// built on a worker thread.
#include <optional>
#include <string>
#include <vector>

#include "core/marker_layout.h"
#include "core/take.h"
#include "prep/corpus_reader.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

inline constexpr const char* kRecordedPrefix = "rec:";

// Lower case, letters and digits only, single spaces: "Hon  köpte bröd." == "hon köpte bröd".
std::string NormaliseSentence(const std::string& text);

// The utterance of `corpus` whose text matches `text` (NormaliseSentence), preferring `emotion`,
// then the train split; nullptr when none.
const prep::CorpusUtterance* FindRecordedUtterance(const prep::Corpus& corpus, const std::string& text,
                                                   const std::string& emotion);

// Take time (s) of the first non-silence viseme of `u` (viseme class 0 is silence), 0 without one.
double SpeechStart(const prep::CorpusUtterance& u);

struct SynthesisTakeInput {
  std::string id;                      // e.g. "synth:happy"
  core::Take synthesised;              // train::SynthesisMarkers (head frame)
  double speech_start_s = 0.0;         // where the synthesised speech starts (SpokenSequence::lead_s)
  const prep::CorpusUtterance* recorded = nullptr;  // with markers; nullptr = synthesised face only
  std::vector<std::string> recorded_marker_names;   // the corpus's marker names
  double offset_mm = 170.0;
};

struct SynthesisTake {
  TakeData data;
  int synthesised_markers = 0;         // the first markers of data.lab
  std::int64_t synthesised_frames = 0;
  std::int64_t recorded_shift = 0;     // recorded frame r is shown at frame r + shift
};

// Builds the take (lab == head frame, identity head pose). Frames: max of the synthesised frames
// and the shifted recorded ones; a shorter part is missing (hidden) after its end.
SynthesisTake BuildSynthesisTake(const SynthesisTakeInput& input, const core::MarkerLayout& layout);

}  // namespace facecap::viewer
