#include "prep/head_frame_fit.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace facecap::prep::detail {

RigidFit FitRigid(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& measured,
                  const std::vector<int>& active) {
  const double count = static_cast<double>(active.size());
  Eigen::Vector3d model_mean = Eigen::Vector3d::Zero(), measured_mean = Eigen::Vector3d::Zero();
  for (int i : active) {
    model_mean += model[static_cast<std::size_t>(i)];
    measured_mean += measured[static_cast<std::size_t>(i)];
  }
  model_mean /= count;
  measured_mean /= count;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // Σ (measured − m̄)(model − h̄)ᵀ
  for (int i : active)
    covariance += (measured[static_cast<std::size_t>(i)] - measured_mean) *
                  (model[static_cast<std::size_t>(i)] - model_mean).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  // A reflection would fit mirrored data better; rigid heads do not mirror, so flip the weakest axis.
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) correction(2, 2) = -1.0;
  RigidFit fit;
  fit.rotation = svd.matrixU() * correction * svd.matrixV().transpose();
  fit.translation = measured_mean - fit.rotation * model_mean;
  double sum = 0.0;
  for (int i : active)
    sum += (fit.rotation * model[static_cast<std::size_t>(i)] + fit.translation - measured[static_cast<std::size_t>(i)]).squaredNorm();
  fit.rms_mm = std::sqrt(sum / count);
  return fit;
}

bool NonCollinear(const std::vector<Eigen::Vector3d>& model, const std::vector<int>& subset) {
  if (subset.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : subset) mean += model[static_cast<std::size_t>(i)];
  mean /= static_cast<double>(subset.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int i : subset) {
    const Eigen::Vector3d d = model[static_cast<std::size_t>(i)] - mean;
    scatter += d * d.transpose();
  }
  const Eigen::Vector3d eigen = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  return eigen[1] > 1.0 * static_cast<double>(subset.size());  // ascending: [1] is the middle one
}

}  // namespace facecap::prep::detail
