#pragma once
// The labels stage: imports the forced aligner's output for a take, maps it from audio time into
// take time through the sync fit, and turns phones into the 25 viseme classes.
//
// Input: labels/<audio-stem>.{TextGrid,json,lab,par} (docs/session-layout.md), in the time of the
// audio file named by the take (`PrepTake::audio_file` from sync, else take.json "audio_file").
// A session-long file holds every capture; only the part inside this take is kept. A per-take
// file may also be named after the take id. Alternatively (use_truth_transcription) the session's
// own time-aligned transcription truth/<take>/phones.TextGrid, which is already in take time.
//
// Output: `PrepTake::labels` with interval tiers "words", "phones", "visemes" spanning
// [0, duration] of the take (take time, s; duration = frames / rate_hz). Gaps that the aligner
// left uncovered inside the take become empty phones and silence visemes, so the visemes tier
// covers the whole take without holes.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/speech/viseme_map.h"
#include "prep/prep_take.h"

namespace facecap::prep {

struct LabelsOptions {
  // Folder of aligner output; empty = <session>/labels.
  std::filesystem::path labels_dir;
  // Phone tier names, tried in order. Each also matches "<speaker> - <name>" (MFA's multi-speaker
  // naming), compared case-insensitively.
  std::vector<std::string> phone_tier_names = {"phones"};
  // Word tier name (same matching); a missing word tier is not an error (HTK files have none).
  std::string word_tier = "words";
  core::PhoneSet phone_set = core::PhoneSet::kEspeakSwedish;
  // When `phone_set` leaves phones unmapped, try every other set (kAllPhoneSets order) and use the
  // first that maps all phones of the take; the set used is reported in the summary. Off by
  // default because a wrong guess (an ASCII SAMPA file that happens to fit ARPAbet) is silent.
  bool detect_phone_set = false;
  // Maps phones unknown to the phone set to this viseme class with a warning instead of failing.
  // Must name a class of the session's viseme map (checked by RunLabels).
  std::optional<std::string> fallback_class;
  // When no aligner output exists, use truth/<take>/phones.TextGrid (take time, no sync needed).
  bool use_truth_transcription = false;
  // Fraction of the take the labels must span (from the first to the last labelled interval).
  double min_coverage = 0.5;

  // Throws OptionsError naming the field: phone_tier_names must be non-empty with non-empty
  // names; fallback_class, when set, non-empty; min_coverage in [0, 1].
  void Check() const;
};

struct LabelsSummary {
  std::filesystem::path source;        // the file read
  bool from_truth = false;             // source is the truth transcription (take time)
  std::string phone_tier;              // name of the tier used as phones
  core::PhoneSet phone_set = core::PhoneSet::kEspeakSwedish;  // the set that mapped the phones
  int words = 0;                       // labelled word intervals in the take
  int phones = 0;                      // labelled (non-silence) phone intervals in the take
  double coverage = 0.0;               // fraction of the take spanned by labels
  std::vector<std::string> fallback_phones;  // unknown phones mapped to fallback_class
  std::vector<std::string> warnings;
};

// Runs the stage on `take` (see the file comment). Requires `context.visemes`. Throws Error
// "take <id>, labels: …" when: the sync stage has not run (audio_offset_s empty) and aligner
// output is to be used; no label file exists (naming the audio file and every name looked for);
// the file has no phone tier (listing the tiers present); the labels lie outside the take or
// cover less than min_coverage of it; phones are unknown to the phone set (listing them, unless
// fallback_class). Errors from reading the file (FormatError, IoError) pass through. On success
// replaces `take.labels` and appends a "labels" history entry.
LabelsSummary RunLabels(PrepTake& take, const SessionContext& context, const LabelsOptions& options);

// The label file RunLabels would read for `take`, or nullopt (exposed for the CLI and viewer).
// `looked_for` receives the file names tried, in order.
std::optional<std::filesystem::path> FindAlignerOutput(const PrepTake& take, const SessionContext& context,
                                                       const LabelsOptions& options,
                                                       std::vector<std::string>* looked_for = nullptr);

}  // namespace facecap::prep
