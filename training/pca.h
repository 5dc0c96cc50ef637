#pragma once
// Principal component analysis of FAP frames, one per emotion (Beskow & Nordenberg §5: ten
// components keep about 99 % of the variance). Components are the eigenvectors of the sample
// covariance, sorted by variance; each component's sign is fixed so its largest-magnitude loading
// is positive, which makes models reproducible across runs and platforms.
#include <optional>

#include <Eigen/Core>

namespace facecap::train {

struct PcaOptions {
  int components = 10;              // K, used unless `variance` is set
  std::optional<double> variance;   // keep the smallest K whose explained share reaches this, in (0, 1]
  // Throws OptionsError naming the field: components >= 1, variance in (0, 1].
  void Check() const;
};

struct Pca {
  Eigen::VectorXd mean;                      // D
  Eigen::MatrixXd components;                // K × D, orthonormal rows
  Eigen::VectorXd explained_variance;        // D, descending: variance along every eigenvector
  Eigen::VectorXd explained_variance_ratio;  // D, descending, sums to 1: the explained-variance curve
  int count() const { return static_cast<int>(components.rows()); }
  int dimension() const { return static_cast<int>(mean.size()); }
  // Share of the variance the kept components explain.
  double KeptVarianceRatio() const;
  // frames × D → frames × K scores.
  Eigen::MatrixXd Project(const Eigen::Ref<const Eigen::MatrixXd>& frames) const;
  // frames × K scores → frames × D.
  Eigen::MatrixXd Reconstruct(const Eigen::Ref<const Eigen::MatrixXd>& scores) const;
};

// `samples` is N × D with finite values (callers drop frames with missing or invalid values).
// Throws Error when N < 2, when a value is not finite, or when all samples are equal; K is
// min(components, D) (or the variance rule's K).
Pca FitPca(const Eigen::Ref<const Eigen::MatrixXd>& samples, const PcaOptions& options);

}  // namespace facecap::train
