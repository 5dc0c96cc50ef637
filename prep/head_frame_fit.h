#pragma once
// The rigid fits behind the head frame (prep/head_frame.h, prep/head_frame_slide.h), on plain
// point lists: `model` in the head frame, `measured` in the lab, `active` the indices used.
#include <vector>

#include <Eigen/Core>

namespace facecap::prep::detail {

struct RigidFit {
  Eigen::Matrix3d rotation;     // lab_from_head
  Eigen::Vector3d translation;  // mm
  double rms_mm;                // RMS distance of the fitted model points from the measured ones
};

// Kabsch without scale: minimises Σ‖R·model_i + t − measured_i‖² over rotations (det +1), closed form.
RigidFit FitRigid(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& measured,
                  const std::vector<int>& active);

// Non-collinear enough for a well-posed rotation: the second principal spread of the model points
// must exceed 1 mm² per point (three points on one line leave a rotation free).
bool NonCollinear(const std::vector<Eigen::Vector3d>& model, const std::vector<int>& subset);

}  // namespace facecap::prep::detail
