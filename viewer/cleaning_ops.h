#pragma once
// The cleaning panel's edits as plain functions over a take (no Qt), each returning the new
// samples as a SampleBlock that a MarkerEditCommand applies and can undo. Gap filling is prep's
// own RunGapFill (prep/gap_fill.h) on a copy of the take; only the chosen marker and frames are
// taken from its result.
#include <cstdint>
#include <string>

#include "prep/gap_fill.h"
#include "viewer/take_document.h"
#include "viewer/take_edits.h"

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

// Writes the edited take: the first save keeps the recorded file as markers_original.c3d, then
// markers.c3d is rewritten (atomically) and take.json gets the "studio" flags object and a
// "studio edit" history entry listing `edits`. Updates take.take_json. Throws IoError/Error.
void SaveTakeEdits(TakeData& take, const std::vector<std::string>& edits);

}  // namespace facecap::viewer
