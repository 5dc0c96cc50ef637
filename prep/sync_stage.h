#pragma once
// The sync prep stage: where each take's frames are in the audio.
//
// FitSessionSync (once per session, before the per-take stages) scans the sync channel of every
// audio file the takes refer to, finds the captures in it (a pulse per frame, start/stop pulses,
// or SMPTE LTC), matches captures to takes, and fits the linear clock model of
// docs/session-layout.md by least squares over every edge:
//     audio time = file_offset + tracker time · (1 + drift·10⁻⁶)
// with one offset per audio file and one drift for the session (one recorder, one crystal).
// Tracker time of frame k of a take is its take.json capture_start_s + k / rate_hz; for LTC it is
// the timecode's frame time, anchored by a take's (capture_start_s, timecode) pair.
//
// RunSync (per take) then cuts the take's audio, all channels, from its first frame for its
// duration into takes/<id>/audio.wav.
#include <map>
#include <string>
#include <vector>

#include "prep/prep_take.h"

namespace facecap::prep {

struct SyncOptions {
  int channel = -1;  // 0-based audio channel with the sync signal; −1 = session.json sync_channel
  // kAuto tries pulses per frame, then start/stop pulses, then LTC, per audio file.
  // kStartStop: one pulse at the first frame and one at the end of the last frame period
  // (first frame + frames / rate), each isolated by ≥ 1 s from any other edge.
  enum Mode { kAuto, kPulses, kStartStop, kLtc } mode = kAuto;
  // A fit whose worst edge residual exceeds this fails (a wrong match or a glitching cable shows
  // up as residuals of a frame period; a good fit leaves a few µs).
  double max_jitter_ms = 1.0;
  // A regular run of at least this many pulses is a capture; shorter runs are not (speech on the
  // sync channel can mimic a few).
  int min_train_pulses = 16;
  // Start/stop pulses stand alone: no other edge within this many seconds.
  double isolation_s = 1.0;
  // Throws OptionsError naming the field: channel ≥ −1, max_jitter_ms > 0, min_train_pulses ≥ 2,
  // isolation_s > 0.
  void Check() const;
};

const char* ToString(SyncOptions::Mode mode);

// The fit of one audio file.
struct FileSync {
  std::string audio_file;           // session-relative
  SyncOptions::Mode mode = SyncOptions::kAuto;  // what was found (never kAuto)
  int polarity = 0;                 // +1 / −1 for pulses, 0 for LTC
  double offset_s = 0;              // audio time of tracker time 0 in this file
  int captures_found = 0;           // pulse trains / start-stop pairs (LTC: decoded frames)
  int takes = 0;                    // takes matched in this file
  std::vector<std::string> unmatched_captures;  // captures left over, e.g. "capture 3: 120 frames at 85.1 s"
  std::int64_t edges = 0;           // edges used in the fit
  double jitter_rms_ms = 0, jitter_max_ms = 0;
};

struct SessionSyncResult {
  double drift_ppm = 0;
  std::vector<FileSync> files;
  // Takes that could not be placed, with the reason ("take <id>, sync: …"): no audio file, a file
  // without usable sync (all its takes), no capture of the take's frame count, a file whose fit
  // residual exceeds max_jitter_ms. The others are fitted without them.
  std::map<std::string, std::string> failed_takes;
  std::int64_t edges = 0;
  double jitter_rms_ms = 0, jitter_max_ms = 0;  // residuals over all edges
};

// Fits the clock model for `takes_in_capture_order` (the session's takes, in capture order) and
// sets each placed take's audio_offset_s (audio time of its frame 0), drift_ppm and audio_file,
// adding a "sync" history entry (step "fit"). Reads the take records' frames, rate_hz,
// capture_start_s, audio_file, studio trims (a trimmed take is found by its whole capture) and,
// for LTC, timecode and timecode_fps. A take that cannot be placed is listed in failed_takes
// with the reason (naming the take, the stage and what was searched) and the rest of the session
// is fitted without it; only when no take can be placed does it throw that Error. Each audio
// file's sync channel is read once, in place where the file stores it plainly (prep/sync_channel.h).
SessionSyncResult FitSessionSync(const SessionContext& session, std::vector<PrepTake*> takes_in_capture_order,
                                 const SyncOptions& options);

struct SyncSummary {
  std::string take_id;
  std::string audio_file;            // source, session-relative
  double offset_s = 0, drift_ppm = 0;
  std::int64_t first_sample = 0;     // in the source
  std::int64_t samples = 0;          // written
  std::int64_t padded_samples = 0;   // zeros where the take runs past the end of the source
  std::filesystem::path output;      // takes/<id>/audio.wav
};

// Cuts the take's audio (all channels) from sample round(audio_offset_s · rate) for
// frames / rate_hz · (1 + drift) seconds into takes/<id>/audio.wav (atomically, not fsync'd: the
// pipeline syncs the file system once), zeros where the take runs past either end of its
// recording. The cut keeps the recording's encoding when it is WAV PCM 16, PCM 24 or float 32 (its
// bytes are copied: the cut decodes to exactly the recording's samples), else it is float 32. No
// resampling: the drift over a take (20 ppm × 10 s = 0.2 ms, ≈ 10 samples at 48 kHz) is below
// what labels or visemes resolve, and the rounding of the start is ≤ half a sample; both are
// documented in the history entry. Reads only the take's part of the recording, so takes are cut
// in parallel. Needs FitSessionSync first (throws Error otherwise).
SyncSummary RunSync(PrepTake& take, const SessionContext& session, const SyncOptions& options);

}  // namespace facecap::prep
