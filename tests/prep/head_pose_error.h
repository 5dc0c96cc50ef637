#pragma once
// Head-pose and head-frame marker error against the simulator's truth, accumulated frame by frame:
// shared by the head-frame tests (head_frame_slide_test) and marker_artefacts_test, so that both
// measure the same thing the same way.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Geometry>

#include "prep/pipeline.h"
#include "tests/sim/sim_test_support.h"

namespace facecap::test {

// Row `row` of a pose table (R row-major from `first_column`) as a rotation.
inline Eigen::Matrix3d PoseRotationAt(const Eigen::MatrixXd& pose, Eigen::Index row, Eigen::Index first_column) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(row, first_column + 3 * i + j);
  return r;
}

// RMS rotation angle, translation and per-axis facial-marker error (head frame) over the frames added.
struct HeadPoseErrors {
  double rotation_sq = 0, translation_sq = 0, face_sq = 0;
  std::int64_t poses = 0, face_values = 0;

  // Frame f of a take after RunHeadFrame, against truth/<take>/head_pose.csv (frame, R, t) and
  // markers_head.csv (frame, then x, y, z per layout marker). The caller skips invalid frames.
  void Add(const prep::PrepTake& take, const prep::SessionContext& context, const Csv& truth_pose, const Csv& truth_head,
           std::int64_t f) {
    const Eigen::Matrix3d estimated = PoseRotationAt(take.head_pose, f, 0), truth = PoseRotationAt(truth_pose.values, f, 1);
    rotation_sq += std::pow(Eigen::AngleAxisd(estimated * truth.transpose()).angle(), 2);
    translation_sq += (take.head_pose.block<1, 3>(f, 9) - truth_pose.values.block<1, 3>(f, 10)).squaredNorm();
    ++poses;
    for (int m : context.layout.IndicesWithRole(core::MarkerRole::kFacial)) {
      const int column = take.head->FindMarker(context.layout.markers[static_cast<std::size_t>(m)].name);
      if (column < 0 || !take.head->IsPresent(f, column)) continue;
      face_sq += (take.head->Position(f, column).cast<double>() - truth_head.values.block<1, 3>(f, 1 + 3 * m).transpose())
                     .squaredNorm();
      face_values += 3;
    }
  }
  double RotationDeg() const { return std::sqrt(rotation_sq / static_cast<double>(std::max<std::int64_t>(1, poses))) * (180.0 / M_PI); }
  double TranslationMm() const { return std::sqrt(translation_sq / static_cast<double>(std::max<std::int64_t>(1, poses))); }
  double FaceMm() const { return std::sqrt(face_sq / static_cast<double>(std::max<std::int64_t>(1, face_values))); }
};

}  // namespace facecap::test
