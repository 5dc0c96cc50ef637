#pragma once
// Audio recorded elsewhere (the paper's DAT case): the markers came from the tracker, the audio
// from a separate recorder — one long file or several, each holding the speech and the tracker's
// sync signal on the recorder's own clock. ImportAudio finds which takes of a session lie in which
// of the given files and points their take.json "audio_file" there, so that `facecap prep` can
// then sync them through its session-wide fit (prep/sync_stage.h).
//
// Per file: the sync channel is searched as the sync stage does (pulse per frame, then start/stop
// pulses, then SMPTE LTC) with the detectors of prep/sync_detect.h, and the captures found are
// matched to the session's takes (MatchCaptures below): pulses and start/stop by frame count, LTC
// by the take's timecode, and in every mode by the capture times — the start differences of the
// takes matched in one file (take.json capture_start_s, tracker clock) must equal the audio-time
// differences of their captures within the recorder's drift. Extra captures (aborted captures
// never saved as takes), takes that are in none of the files and files given in any order are
// all fine. A take is imported when it is found in exactly one file, unambiguously.
//
// Memory: each file is read whole (core/io/audio_file.h), one file at a time, because the
// detectors scan the sync channel as one array: peak ≈ samples × channels × 4 bytes of the largest
// file (1 h of 48 kHz stereo ≈ 1.4 GB), the same as prep's sync stage needs for that file later.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "prep/capture_match.h"
#include "prep/sync_stage.h"

namespace facecap::prep {

struct AudioImportOptions {
  int channel = -1;                              // 0-based sync channel; −1 = session.json sync_channel
  SyncOptions::Mode mode = SyncOptions::kAuto;   // as the sync stage: pulses, then start/stop, then LTC
  // The recorder's clock may run this far from the tracker's (a few ppm is usual; consumer
  // recorders stay within ±100).
  double max_drift_ppm = 200;
  // Allowed on every start difference besides the drift: the tracker's capture_start_s and the
  // detected edges are far better than this; LTC adds one timecode frame (frame 0's timecode is
  // the frame it started in).
  double tolerance_ms = 5;
  bool replace = false;    // also re-point takes that already have an audio_file
  bool dry_run = false;    // report only: nothing is copied, linked or written
  // Files outside the session folder go to <session>/audio/<name>: a hard link when it is on the
  // same file system (no second copy of an hour of audio), else a copy.
  bool hard_link = true;
  // Throws OptionsError naming the field: channel ≥ −1, max_drift_ppm in [0, 10000],
  // tolerance_ms in (0, 1000].
  void Check() const;
};

// One given file.
struct ImportedFile {
  std::filesystem::path source;                  // as given
  std::string audio_file;                        // session-relative name the takes get ("" when unusable)
  // "in session" (already in the folder), "hard link", "copy", "already there" (identical bytes
  // under that name), or "" when no take is imported from it. A dry run says "hard link" where
  // links are allowed; the real run copies instead where linking fails (another file system).
  std::string placement;
  SyncOptions::Mode mode = SyncOptions::kAuto;   // what was found (kAuto: nothing)
  double duration_s = 0;
  std::vector<std::string> captures;             // "capture 3: 215 frames at 12.30 s", LTC "LTC 10:00:01:00–… at 1.20 s"
  std::vector<std::string> unmatched_captures;   // of those, the ones no take was matched to
  std::vector<std::string> takes;                // takes found in this file (whether imported or not)
  std::string error;                             // unreadable, no sync, destination taken; empty when fine
  std::vector<std::string> warnings;
};

struct ImportedTake {
  enum Result {
    kImported,    // audio_file set (or would be, in a dry run)
    kUnchanged,   // already has this audio_file
    kLeftAlone,   // found, but already has another audio_file (no --replace)
    kNotFound,    // in none of the files
    kAmbiguous,   // in two files, or fits two captures of one equally well
    kRefused,     // found, but its file could not be placed (see that file's error)
    kSkipped,     // take.json unreadable or without capture_start_s
  };
  std::string take_id;
  Result result = kNotFound;
  std::string audio_file;      // where it was found (session-relative), empty when not found
  std::string source;          // the given file it was found in
  int capture = 0;             // 1-based capture index in that file (LTC: the timecode run)
  double frame0_audio_s = 0;   // audio time of its frame 0 in that file
  std::string mode;            // "pulse per frame", "start/stop pulses", "LTC"
  std::string previous_audio_file;  // what take.json had, when it had one
  std::string reason;          // why it was not imported, or what it replaced
};

const char* ToString(ImportedTake::Result result);

struct AudioImportReport {
  bool dry_run = false;
  std::vector<ImportedFile> files;   // in the order given
  std::vector<ImportedTake> takes;   // every take of the session, in capture order
  std::vector<std::string> notes;    // session-wide remarks (e.g. takes prep cannot sync yet)
  int Count(ImportedTake::Result result) const;
  bool ok() const;                   // no file error and no ambiguous take
  nlohmann::json ToJson() const;
};

// Finds the session's takes in `files` (WAV or FLAC, any order) and sets take.json "audio_file"
// of each take found in exactly one file (with an "audio import" history entry: file, source,
// capture, frame0_audio_s, mode), placing files from outside the session under audio/ first.
// Never overwrites a different file already in audio/ (that file's error names both; its takes
// are refused) and never writes onto the given files. A file that cannot be read or holds no
// sync is reported in its ImportedFile::error and the other files still count. Throws
// OptionsError for bad options, IoError/FormatError when session.json is unreadable or the
// session has no takes/ folder, IoError when a file cannot be placed or a take.json written,
// CancelledError when cancelled (checked between files; once writing starts it runs to the end).
AudioImportReport ImportAudio(const std::filesystem::path& session_dir, const std::vector<std::filesystem::path>& files,
                              const AudioImportOptions& options, const JobControl& job = {});

}  // namespace facecap::prep
