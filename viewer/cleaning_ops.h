#pragma once
// The cleaning panel's edits as plain functions over a take (no Qt), each returning the new
// samples as a SampleBlock that a MarkerEditCommand applies and can undo. Gap filling is prep's
// own RunGapFill (prep/gap_fill.h) on a copy of the take; only the chosen marker and frames are
// taken from its result.
#include <cstdint>
#include <string>
#include <vector>

#include "prep/gap_fill.h"
#include "viewer/take_document.h"
#include "viewer/take_edits.h"
#include "viewer/take_trim.h"

namespace facecap::viewer {

struct FillResult {
  SampleBlock block;               // the marker's samples over the range after filling
  std::int64_t filled = 0;         // samples that were missing and now have a position
  std::int64_t still_missing = 0;  // missing samples in the range the method could not fill
  prep::GapFillSummary summary;    // of the whole-take run (method counts)
};

// Fills missing samples of `marker` in [first, end) with `method`; filled samples get
// kFilled | kEdited. Gaps touching the take's start or end stay missing (prep's rule). Throws
// facecap::Error (bad range) or what RunGapFill throws.
FillResult ComputeFill(const TakeData& take, const prep::SessionContext& context, int marker, std::int64_t first,
                       std::int64_t end, prep::GapFillOptions::Method method, const JobControl& job = {});
// The samples of `marker` in [first, end) deleted (missing, no flags).
SampleBlock ComputeDelete(const TakeData& take, int marker, std::int64_t first, std::int64_t end);
// Markers `a` and `b` exchanged over [first, end) (a mislabelled stretch); samples get kEdited.
SampleBlock ComputeSwap(const TakeData& take, int a, int b, std::int64_t first, std::int64_t end);

// Frames in [first, end) where both `source` and `target` have a sample: what a relabel (or an
// assignment, with source = the unlabelled track) would overwrite.
std::int64_t CountOverlap(const core::Take& source_take, int source, const core::Take& target_take, int target,
                          std::int64_t first, std::int64_t end);
// The samples of `source` in [first, end) moved to `target` (a stretch given the wrong label):
// the target gets the source's positions, residuals kept, flags kEdited; the source is missing
// over the range; frames where the source has no sample keep the target's own. Throws Error for
// source == target, a bad range, or (unless `overwrite`) when the target has samples where the
// source has too.
SampleBlock ComputeRelabel(const TakeData& take, int source, int target, std::int64_t first, std::int64_t end,
                           bool overwrite = false);

// An unlabelled track (markers_unlabelled.c3d) with samples in a frame range.
struct UnlabelledTrack {
  int track = 0;        // index in TakeData::unlabelled
  std::string name;     // "U17"
  std::int64_t first = 0, last = 0;  // its first and last sample in the whole take
  std::int64_t samples_in_range = 0;
};
// Tracks with at least one sample in [first, end), by first sample. Empty without unlabelled data.
std::vector<UnlabelledTrack> UnlabelledTracksIn(const TakeData& take, std::int64_t first, std::int64_t end);
// `target`'s samples over [first, end) with the track's samples copied in where the track has
// them (flags kEdited); elsewhere the target keeps its own. Throws Error when the take has no
// unlabelled tracks, for a bad track or range, a track without samples in the range, or (unless
// `overwrite`) when the target already has samples where the track has.
SampleBlock ComputeAssign(const TakeData& take, int track, int target, std::int64_t first, std::int64_t end,
                          bool overwrite = false);

// Writes the edited take: the first save keeps the recorded file as markers_original.c3d, then
// markers.c3d is rewritten (atomically) and take.json gets the "studio" flags object and a
// "studio edit" history entry listing `edits`. `trims` are the trims in effect since the take
// was opened, in order (the markers in `take` are already cut): take.json's timing and row lists
// move (TrimTakeJson), markers_unlabelled.c3d is cut the same way (the recorded one is kept as
// markers_unlabelled_original.c3d) and takes/<id>/labels.TextGrid (take time) is shifted and cut
// (its content before the studio kept in takes/<id>/studio_originals/, label_history.h).
// Updates take.info. Throws IoError/Error.
void SaveTakeEdits(TakeData& take, const std::vector<std::string>& edits, const std::vector<TrimRange>& trims = {});

}  // namespace facecap::viewer
