#pragma once
// Trimming a take to frames [first, end): plain functions (no Qt) that cut the markers (every
// per-sample array, analog channels, events), the head frame, the unlabelled tracks, take.json's
// timing and row lists, and labels kept in take time. Frame 0 of the trimmed take is the old
// frame `first`, so everything that is counted from frame 0 moves by first / rate_hz:
//   - take.json: frames, first_frame and tracker_first_frame (+first), capture_start_s
//     (+first/rate, so prep's sync still finds the frames on the tracker clock), timecode (+ the
//     same number of timecode frames), dropped_frames, gaps and events (shifted, cut to the take);
//   - takes/<id>/labels.TextGrid (take time): times shifted, intervals cut to the take;
//   - truth/<id>/ files (simulated sessions) stay as generated: they describe the recording; the
//     "studio trim" history entries say how far take time moved (TrimmedSeconds) and the studio's
//     label and audio lookups add it.
// Aligner output (labels/<audio>.TextGrid, audio time) does not change.
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/annotation.h"
#include "core/take.h"
#include "core/take_info.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

// Rows [first, end) of the take they were applied to.
struct TrimRange {
  std::int64_t first = 0, end = 0;
  std::int64_t frames() const { return end - first; }
};
// Several trims applied one after the other, as one range of the first take.
TrimRange ComposeTrims(const std::vector<TrimRange>& trims);

// Throws facecap::Error saying why when trimming `take` to [first, end) is not possible or not
// safe: an empty range or one outside the take, the whole take (nothing to trim), a take prep
// has already cut audio or fitted a sync for (takes/<id>/audio.wav, a "sync fit" history entry:
// they are anchored to the old frame 0; trim before prep), or a timecode that cannot move by a
// whole number of its frames.
void CheckTrim(const TakeData& take, std::int64_t first, std::int64_t end);

// The rows [first, end) of `take`: positions, residuals, camera masks, flags; analog samples of
// those frames; events inside them, shifted; first_frame + first.
core::Take TrimRows(const core::Take& take, std::int64_t first, std::int64_t end);
// `take` with lab, head, head_pose and unlabelled cut to [first, end).
TakeData TrimTakeData(const TakeData& take, std::int64_t first, std::int64_t end);

// The take record after the trim (keys as above) with a "studio trim" history entry, whose
// "before" object holds the timing keys as they were (TimingOf), so a revert can put them back.
// `frames_before` is the frame count before the trim. A timecode without a timecode_fps counts at
// 30 fps. Throws Error for a timecode that does not parse.
core::TakeInfo TrimTakeInfo(const core::TakeInfo& info, TrimRange range, std::int64_t frames_before, double rate_hz);
// Labels in take time after the take's time moved by `shift_s`: every time − shift_s, intervals
// and points outside [0, duration_s] dropped, the rest clipped to it.
core::Annotation ShiftAnnotation(const core::Annotation& annotation, double shift_s, double duration_s);
// Seconds of take time the saved trims removed from the recording's start (their "studio trim"
// entries since the last "studio revert"): what to add to a take time to get the time in files
// written before any trim.
double TrimmedSeconds(const core::TakeInfo& info);

// take.json's keys that a trim changes, as TakeInfo::ToJson writes them (absent ones as null):
// frames, first_frame, capture_start_s, timecode, dropped_frames, gaps and, for recorded takes,
// tracker_first_frame, dropped_frame_count, events, audio_offset_estimate_s.
nlohmann::json TimingOf(const core::TakeInfo& info);
// `info` with those keys set from `timing` (null removes the key). Throws FormatError when the
// result is not a valid take record.
core::TakeInfo WithTiming(const core::TakeInfo& info, const nlohmann::json& timing);

}  // namespace facecap::viewer
