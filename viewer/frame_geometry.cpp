#include "viewer/frame_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facecap::viewer {

const char* ToString(MarkerState state) {
  switch (state) {
    case MarkerState::kMeasured: return "measured";
    case MarkerState::kFilled: return "filled";
    case MarkerState::kEdited: return "edited";
    case MarkerState::kInvalid: return "invalid";
    case MarkerState::kMissing: return "missing";
  }
  return "?";
}

MarkerState StateOf(std::uint8_t flags, bool present) {
  if (!present) return MarkerState::kMissing;
  if (flags & core::kFilled) return MarkerState::kFilled;
  if (flags & core::kEdited) return MarkerState::kEdited;
  if (flags & core::kInvalid) return MarkerState::kInvalid;
  return MarkerState::kMeasured;
}

std::vector<SampleRun> StateRuns(const core::Take& take, int marker, MarkerState state) {
  std::vector<SampleRun> runs;
  for (std::int64_t f = 0; f < take.frame_count(); ++f) {
    if (StateOf(take.flags(f, marker), take.IsPresent(f, marker)) != state) continue;
    if (!runs.empty() && runs.back().end() == f) ++runs.back().frames;
    else runs.push_back({marker, f, 1});
  }
  return runs;
}

namespace {

Eigen::Isometry3d Pose(const TakeData& take, std::int64_t f) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 9; ++i) pose.linear()(i / 3, i % 3) = take.head_pose(f, i);
  pose.translation() = Eigen::Vector3d(take.head_pose(f, 9), take.head_pose(f, 10), take.head_pose(f, 11));
  return pose;
}

}  // namespace

void ComputeFramePoints(const TakeData& take, std::int64_t frame, CoordinateFrame coordinates, FramePoints& out) {
  const int markers = take.lab.marker_count();
  out.positions.resize(markers);
  out.states.resize(markers);
  if (take.frames() == 0) {
    std::fill(out.states.begin(), out.states.end(), MarkerState::kMissing);
    out.pose_valid = false;
    return;
  }
  const std::int64_t f = std::clamp<std::int64_t>(frame, 0, take.frames() - 1);
  out.frame = f;
  out.coordinates = coordinates == CoordinateFrame::kHead && take.HasHead() ? CoordinateFrame::kHead : CoordinateFrame::kLab;
  const core::Take& source = out.coordinates == CoordinateFrame::kHead ? *take.head : take.lab;
  const float* row = source.positions.row(f).data();
  const std::uint8_t* flags = take.lab.flags.row(f).data();
  for (int m = 0; m < markers; ++m) {
    out.positions[m] = Eigen::Vector3f(row[3 * m], row[3 * m + 1], row[3 * m + 2]);
    const bool present = std::isfinite(row[3 * m]) && std::isfinite(row[3 * m + 1]) && std::isfinite(row[3 * m + 2]);
    out.states[m] = StateOf(flags[m], present);
  }
  out.pose_valid = take.PoseValid(f);
  if (out.coordinates == CoordinateFrame::kHead) {
    out.head_in_view = Eigen::Isometry3d::Identity();
    out.pose_valid = out.pose_valid || take.HasHead();
  } else if (out.pose_valid) {
    out.head_in_view = Pose(take, f);
  }
}

std::vector<Eigen::Vector3f> TrailPoints(const TakeData& take, int marker, std::int64_t first, std::int64_t end,
                                         CoordinateFrame coordinates) {
  const core::Take& source = coordinates == CoordinateFrame::kHead && take.HasHead() ? *take.head : take.lab;
  std::vector<Eigen::Vector3f> points;
  first = std::max<std::int64_t>(first, 0);
  end = std::min(end, take.frames());
  if (end > first) points.reserve(static_cast<std::size_t>(end - first));
  for (std::int64_t f = first; f < end; ++f)
    if (source.IsPresent(f, marker)) points.emplace_back(source.Position(f, marker));
  return points;
}

}  // namespace facecap::viewer
