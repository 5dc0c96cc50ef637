#pragma once
// The rigid fits behind the head frame (prep/head_frame.h, prep/head_frame_slide.h), on plain
// point lists: `model` in the head frame, `measured` in the lab, `active` the indices used.
#include <cmath>
#include <cstddef>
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

// The bone-tolerance rule on a set of points (indices in `kept`, in/out): while more than
// `min_kept` remain, the point in the most pairs with |deviation(i, j)| > threshold (ties: the
// larger summed deviation) is dropped, until every remaining pair agrees. Returns how many were
// dropped. A template, so the per-frame deviation inlines.
template <typename PairDeviation>
int DropDisagreeing(std::vector<int>& kept, std::size_t min_kept, double threshold, const PairDeviation& deviation) {
  int dropped = 0;
  while (kept.size() > min_kept) {
    int worst = -1, worst_count = 0;
    double worst_excess = 0.0;
    for (std::size_t a = 0; a < kept.size(); ++a) {
      int count = 0;
      double excess = 0.0;
      for (std::size_t b = 0; b < kept.size(); ++b) {
        if (a == b) continue;
        const double d = std::abs(deviation(kept[a], kept[b]));
        if (d > threshold) {
          ++count;
          excess += d;
        }
      }
      if (count > worst_count || (count == worst_count && count > 0 && excess > worst_excess)) {
        worst = static_cast<int>(a);
        worst_count = count;
        worst_excess = excess;
      }
    }
    if (worst < 0) break;
    kept.erase(kept.begin() + worst);
    ++dropped;
  }
  return dropped;
}

}  // namespace facecap::prep::detail
