#pragma once
// The labels stage: imports the forced aligner's output for a take, maps it from audio time into
// take time through the sync fit, and turns phones into the 25 viseme classes.
//
// Input, found by FindLabelFile in the labels folder (LabelsOptions::labels_dir, default
// <session>/labels), in one of two time bases, never guessed:
//  - Per-recording output (LabelTimeBase::kAudio): labels/<audio-stem>.{TextGrid,json,lab,par}
//    (docs/session-layout.md), in the time of the audio file named by the take
//    (`PrepTake::audio_file` from sync, else take.json "audio_file"); mapped into take time through
//    the sync fit. A session-long file holds every capture; only the part inside this take is kept.
//    A per-take file may also be named after the take id (still in its recording's time).
//  - Per-take output of an aligner export (LabelTimeBase::kTake, docs/aligner.md): the folder
//    holds a copy of the export's manifest (facecap_aligner.json, prep/aligner_export.h), and the
//    take's file is <speaker>/<take-id>.{TextGrid,json} as the Montreal Forced Aligner writes it,
//    in the time of the exported wav: time 0 = the take's frame 0. The manifest's presence is what
//    says so; a folder laid out that way without it is an error that says to copy it.
// Alternatively (use_truth_transcription) the session's own time-aligned transcription
// truth/<take>/phones.TextGrid, which is already in take time.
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
  // The aligner's phone set for per-recording files. Per-take output of an aligner export is read
  // with the phone set its manifest names (chosen at export: ipa for MFA's swedish_mfa). In the
  // ipa set, MFA's tone letters (˥˧ ˥˩ ˧˩ ˩) and aspiration (ʰ) are ignored when looking phones up.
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
  // Per-take output (kTake): how far the file's xmax may be from the exported wav's duration (s).
  // Aligners write xmax = the wav's duration, some rounded to 1 ms; a mismatch beyond this means
  // the file belongs to another take or export.
  double max_duration_mismatch_s = 0.01;

  // Throws OptionsError naming the field: phone_tier_names must be non-empty with non-empty
  // names; fallback_class, when set, non-empty; min_coverage in [0, 1];
  // max_duration_mismatch_s >= 0.
  void Check() const;
};

// How the times of a label file relate to the take.
enum class LabelTimeBase {
  kAudio,  // time of the take's audio file (per-recording aligner output); needs the sync stage
  kTake,   // time 0 = the take's frame 0 (an aligner export's per-take output, or the truth)
};
const char* ToString(LabelTimeBase base);  // "audio", "take"

struct LabelFile {
  std::filesystem::path file;
  LabelTimeBase time_base = LabelTimeBase::kAudio;
  std::filesystem::path manifest;      // kTake: the facecap_aligner.json that says so
};

struct LabelsSummary {
  std::filesystem::path source;        // the file read
  bool from_truth = false;             // source is the truth transcription (take time)
  LabelTimeBase time_base = LabelTimeBase::kAudio;
  std::filesystem::path manifest;      // per-take aligner output: the manifest used
  std::string phone_tier;              // name of the tier used as phones
  core::PhoneSet phone_set = core::PhoneSet::kEspeakSwedish;  // the set that mapped the phones
  int words = 0;                       // labelled word intervals in the take
  int phones = 0;                      // labelled (non-silence) phone intervals in the take
  double coverage = 0.0;               // fraction of the take spanned by labels
  std::vector<std::string> fallback_phones;  // unknown phones mapped to fallback_class
  std::vector<std::string> warnings;
};

// Runs the stage on `take` (see the file comment). Requires `context.visemes`. Throws Error
// "take <id>, labels: …" when: aligner output in audio time is to be used and the sync stage has
// not run (audio_offset_s empty); no label file exists (naming the folder and every name looked
// for, and saying to copy the manifest when MFA-style speaker folders lie there without one); the
// file has no phone tier (listing the tiers present); the labels lie outside the take or cover
// less than min_coverage of it; phones are unknown to the phone set (listing them, unless
// fallback_class). For an aligner export's per-take output also when: the manifest is of an
// unfinished export or another session; the take is not in it (with the reason it was skipped);
// the take's frames changed since the export; the file's xmax is off the exported duration by
// more than max_duration_mismatch_s (naming the file, its xmax and the take's duration). Errors
// from reading the files (FormatError, IoError) pass through. On success replaces `take.labels`
// and appends a "labels" history entry (source, time base, phone set, counts).
LabelsSummary RunLabels(PrepTake& take, const SessionContext& context, const LabelsOptions& options);

// The label file RunLabels would read for `take` and its time base, or nullopt. `looked_for`
// receives the file names tried, in order (relative to the labels folder). Throws Error when the
// labels folder is the speaker folder of an aligner output (its parent holds the manifest: pass
// the parent), FormatError/IoError when a manifest there cannot be read.
std::optional<LabelFile> FindLabelFile(const PrepTake& take, const SessionContext& context,
                                       const LabelsOptions& options, std::vector<std::string>* looked_for = nullptr);

}  // namespace facecap::prep
