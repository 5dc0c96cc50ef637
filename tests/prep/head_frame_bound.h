#pragma once
// The noise bound of a rigid fit on reference markers, shared by the head-frame tests.
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

namespace facecap::test {

struct ReferenceBound {
  int count = 0;
  double rms_radius_mm = 0;  // RMS distance of the points from their centroid
  double exact_rms_rad = 0;  // RMS rotation angle of the fit for isotropic noise sigma
};

// The exact small-noise prediction of a Kabsch fit's RMS rotation angle, σ·sqrt(trace(J⁻¹)) with
// J = Σ(|p|²I − ppᵀ) over the centred points (FACTS.md §5).
inline ReferenceBound RigidFitBound(const std::vector<Eigen::Vector3d>& points, double sigma_mm) {
  ReferenceBound bound;
  bound.count = static_cast<int>(points.size());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= bound.count;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  double sum = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - centroid;
    sum += d.squaredNorm();
    inertia += d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose();
  }
  bound.rms_radius_mm = std::sqrt(sum / bound.count);
  bound.exact_rms_rad = sigma_mm * std::sqrt(inertia.inverse().trace());
  return bound;
}

}  // namespace facecap::test
