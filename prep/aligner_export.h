#pragma once
// A session as a corpus for the Montreal Forced Aligner (MFA), and the manifest that lets the
// labels stage take MFA's output back in take time (docs/aligner.md).
//
// Layout written into the export folder DIR (MFA's speaker-folder corpus layout):
//   DIR/facecap_aligner.json        the manifest (AlignerManifest below)
//   DIR/<speaker>/<take-id>.wav     the take's speech channel, mono 16-bit PCM at the recording's
//                                   rate, from the take's frame 0 for its duration: the cut prep's
//                                   sync stage makes (takes/<id>/audio.wav), one channel of it
//   DIR/<speaker>/<take-id>.lab     the take's prompt text (take.json "text"), UTF-8, one line
// <speaker> is the session's actor made a safe folder name (SpeakerFolderName).
//
// Time base: time 0 of a wav (and of the TextGrid MFA writes for it) is the take's frame 0. The
// wav's samples run on the audio recorder's clock, so file time f is take time
// (first_sample / audio_rate_hz + f − offset_s) / (1 + drift_ppm·10⁻⁶): f itself up to the start
// rounding (≤ half a sample) and the drift (a few ppm), both applied by the labels stage.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/speech/viseme_map.h"

namespace facecap::prep {

// The manifest's file name, in the export folder. The labels stage reads aligner output in take
// time only from a folder that holds a copy of it (docs/aligner.md).
inline constexpr const char* kAlignerManifestName = "facecap_aligner.json";

// One exported take.
struct AlignerTake {
  std::string id;
  std::string wav, lab;             // relative to the export folder: "<speaker>/<id>.wav"
  std::string text;                 // what the .lab holds (one line, no newline)
  std::string audio_file;           // the session-relative recording the cut comes from
  double audio_rate_hz = 0;         // the recording's rate = the wav's
  std::int64_t first_sample = 0;    // sample of audio_file at the wav's sample 0
  std::int64_t samples = 0;         // the wav's length
  std::int64_t padded_samples = 0;  // zeros where the take ran past the end of the recording
  double offset_s = 0;              // the sync fit: audio time of the take's frame 0
  double drift_ppm = 0;             // the sync fit: the audio clock's drift
  std::int64_t frames = 0;          // the take as exported (take.json frames, rate_hz)
  double rate_hz = 0;
  double duration_s() const { return rate_hz > 0 ? static_cast<double>(frames) / rate_hz : 0.0; }
  double wav_duration_s() const { return audio_rate_hz > 0 ? static_cast<double>(samples) / audio_rate_hz : 0.0; }
};

struct AlignerSkippedTake {
  std::string id;
  std::string reason;  // e.g. "no audio_file in take.json (recorded without audio)"
};

struct AlignerManifest {
  static constexpr int kVersion = 1;
  std::string session;                    // session.json "name"
  std::filesystem::path session_dir;      // absolute, as exported
  std::string speaker;                    // the speaker folder
  int speech_channel = 0;                 // 0-based channel of the recording that was written
  // The phone set of the dictionary the user aligns with (prep maps the aligner's phones with it).
  core::PhoneSet phone_set = core::PhoneSet::kIpa;
  // False while an export is writing (the manifest is written first and last), so an interrupted
  // export is recognised as one and the labels stage refuses it.
  bool complete = false;
  std::vector<AlignerTake> takes;
  std::vector<AlignerSkippedTake> skipped;

  const AlignerTake* FindTake(const std::string& id) const;
  const AlignerSkippedTake* FindSkipped(const std::string& id) const;

  std::string ToJsonText() const;
  // Throws FormatError naming `source_name` and the field (byte offset for JSON syntax errors):
  // not an object, format other than "facecap-aligner-corpus", a newer version, a missing or
  // wrongly typed field, an unknown phone set.
  static AlignerManifest FromJsonText(const std::string& text, const std::string& source_name);
  // Throws IoError when unreadable, FormatError as above.
  static AlignerManifest Load(const std::filesystem::path& path);
};

// `actor` as a folder name MFA can use as the speaker: ASCII letters, digits, '-', '_', '.' and
// non-ASCII UTF-8 letters (å, ä, ö) are kept, every other run of characters becomes one '_', and
// leading/trailing '_', '.', '-' are dropped ("simulated actor (seed 3)" → "simulated_actor_seed_3").
// Falls back to `fallback` made safe the same way, then to "speaker".
std::string SpeakerFolderName(const std::string& actor, const std::string& fallback);

struct AlignerExportOptions {
  std::filesystem::path out_dir;          // the export folder DIR (required)
  std::vector<std::string> take_ids;      // only these takes; empty = every take of the session
  core::PhoneSet phone_set = core::PhoneSet::kIpa;  // recorded in the manifest (swedish_mfa is IPA)
  int threads = 0;                        // 0 = hardware concurrency
  // Throws OptionsError naming the field: out_dir non-empty, threads >= 0, take_ids without
  // empty or repeated ids.
  void Check() const;
};

struct AlignerExportSummary {
  std::filesystem::path out_dir;
  std::filesystem::path manifest;         // out_dir / kAlignerManifestName
  std::string speaker;
  std::vector<AlignerTake> takes;         // written, in capture order
  std::vector<AlignerSkippedTake> skipped;  // not written, each with the reason
  std::vector<std::string> removed;       // files of an earlier export of this session removed
  double seconds = 0;
};

// Writes the export (layout above) of `session_dir` into options.out_dir. Reads the session only
// (session.json, take.json files, the recordings); writes nothing into it. Fits the session's
// clock model as prep does (FitSessionSync over every take with audio, in capture order) and cuts
// each take with RunSync, into a scratch folder outside the session.
// Takes without an audio_file, whose recording is missing, without prompt text, or whose
// recording lacks the speech channel are skipped and listed with the reason (not an error).
// Throws, before writing anything: OptionsError for bad options; Error naming the folder when
// out_dir is a file, or is not empty and not an earlier export of this session (a folder holding
// a facecap_aligner.json of the same session folder and only the files it lists — those are
// replaced, and files of takes no longer exported removed); Error naming unknown take ids; Error
// when the sync fit fails (its message names the take and what was searched). CancelledError
// when job.cancel is set (the manifest then stays marked incomplete).
AlignerExportSummary ExportForAligner(const std::filesystem::path& session_dir, const AlignerExportOptions& options,
                                      const JobControl& job = {});

}  // namespace facecap::prep
