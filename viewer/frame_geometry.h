#pragma once
// What the 3D view draws for one frame, computed without VTK or Qt so it can be tested and
// benchmarked on its own: each marker's position in the chosen frame of reference, its state
// (which decides its colour), and the head frame's pose in that frame.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "viewer/take_document.h"

namespace facecap::viewer {

enum class CoordinateFrame { kLab, kHead };

enum class MarkerState : std::uint8_t { kMeasured, kFilled, kEdited, kInvalid, kMissing };
const char* ToString(MarkerState state);
// Filled wins over edited (a fill flags its samples kFilled | kEdited, and docs/studio.md shows
// them orange), edited over measured; no position is kMissing whatever the flags say.
MarkerState StateOf(std::uint8_t flags, bool present);

// Maximal runs of frames where `marker`'s state (StateOf) is `state`: the timeline's filled and
// edited strips, so they colour a sample as the 3D view does.
std::vector<SampleRun> StateRuns(const core::Take& take, int marker, MarkerState state);

struct FramePoints {
  std::int64_t frame = 0;
  CoordinateFrame coordinates = CoordinateFrame::kLab;  // the frame actually used (head falls back to lab)
  std::vector<Eigen::Vector3f> positions;  // per marker, mm; NaN when missing
  std::vector<MarkerState> states;         // per marker
  bool pose_valid = false;                 // head_in_view is meaningful
  Eigen::Isometry3d head_in_view = Eigen::Isometry3d::Identity();  // head frame → view frame
};

// Fills `out` for `frame` (clamped to the take). Reuses out's storage, so a playing view allocates
// nothing per frame.
void ComputeFramePoints(const TakeData& take, std::int64_t frame, CoordinateFrame coordinates, FramePoints& out);

// Positions of `marker` over frames [first, end) in `coordinates` (a trail); missing samples are
// left out.
std::vector<Eigen::Vector3f> TrailPoints(const TakeData& take, int marker, std::int64_t first, std::int64_t end,
                                         CoordinateFrame coordinates);


}  // namespace facecap::viewer
