#pragma once
// The cleaning panel's edits as plain functions over a take (no Qt), each returning the new
// samples as a SampleBlock that a MarkerEditCommand applies and can undo. Gap filling is prep's
// own RunGapFill (prep/gap_fill.h) on a copy of the take; only the chosen markers and frames are
// taken from its result (ComputeFills, shared by the cleaning panel and the gap manager).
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
  std::vector<prep::GapReport> reports;  // of the marker's gaps that overlap the range
  std::vector<std::string> unfilled;     // why each of those gaps was left missing (DescribeUnfilled)
};

// Why prep left a gap missing, in the user's terms: "at the take's end (no sample after it)",
// "90 frames = 1.5 s, longer than the maximum 1 s", else prep's own reason.
std::string DescribeUnfilled(const prep::GapReport& report, std::int64_t take_frames, double max_gap_s);

// One stretch of one marker to fill and how: the method and donors (prep::GapFillOptions'
// method and donors) for this stretch only.
struct FillRequest {
  int marker = 0;
  std::int64_t first = 0, end = 0;  // [first, end)
  prep::GapFillOptions::Method method = prep::GapFillOptions::Method::kAuto;
  std::vector<std::string> donors;  // empty = prep's choice
};
struct FillOutcome {
  std::int64_t filled = 0;         // samples of the request's range that were missing and now have a position
  std::int64_t still_missing = 0;  // missing samples of the range left missing
  // prep's reports of the gaps of the marker that overlap the range (in the frame prep worked on:
  // the head frame where the take has one).
  std::vector<prep::GapReport> reports;
};
struct FillsResult {
  // The markers of the requests that filled something (all requests' when none did), over the
  // frames from the first of them to the end of the last, after filling: one block, so the whole
  // fill is one MarkerEditCommand and one undo. Samples outside the requests' ranges, and every
  // sample that was present, are the take's own.
  SampleBlock block;
  std::vector<FillOutcome> outcomes;  // one per request, in order
  std::int64_t filled = 0, still_missing = 0;
  std::vector<prep::GapFillSummary> summaries;  // of prep's runs (one per method and donors)
};

// The one gap-fill workflow of the studio (the cleaning panel's fill and the gap manager's):
// prep's own RunGapFill on a copy of the take with `options` — the filler prep and `facecap fill`
// run — once per distinct method and donors, restricted to the requests' markers, every run from
// the take as it is (prep fills from a snapshot, so a gap's values do not depend on which other
// gaps are filled with it: they are what FillTakeGaps/RunGapFill give on the whole take). Only the
// requests' ranges are taken from the result; filled samples get kFilled | kEdited. `options`'
// method, donors and markers are replaced per run. Gaps touching the take's start or end, or
// longer than options.max_gap_s, stay missing (prep's rules; the reports say why). A later
// request overlapping an earlier one wins. Throws facecap::Error (bad marker or range, no
// requests) or what RunGapFill throws (OptionsError for a bad option or an unknown donor).
// The open take as prep's RunGapFill sees it (id, folder, lab markers, head frame and pose): what
// every fill works on, and what a test compares a fill against.
prep::PrepTake AsPrepTake(const TakeData& take);

FillsResult ComputeFills(const TakeData& take, const prep::SessionContext& context, const std::vector<FillRequest>& requests,
                         const prep::GapFillOptions& options, const JobControl& job = {});

// Fills missing samples of `marker` in [first, end) with `method` (ComputeFills with one request
// and a maximum gap length of the whole take: the user chose this stretch). Throws as ComputeFills.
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
