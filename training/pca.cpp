#include "training/pca.h"

#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/options.h"

namespace facecap::train {

void PcaOptions::Check() const {
  CheckOption(components >= 1, "pca", "components", components, "must be >= 1");
  if (variance)
    CheckOption(*variance > 0.0 && *variance <= 1.0, "pca", "variance", *variance, "must be in (0, 1]");
}

double Pca::KeptVarianceRatio() const {
  return count() == 0 ? 0.0 : explained_variance_ratio.head(count()).sum();
}

Eigen::MatrixXd Pca::Project(const Eigen::Ref<const Eigen::MatrixXd>& frames) const {
  FACECAP_CHECK(frames.cols() == mean.size());
  return (frames.rowwise() - mean.transpose()) * components.transpose();
}

Eigen::MatrixXd Pca::Reconstruct(const Eigen::Ref<const Eigen::MatrixXd>& scores) const {
  FACECAP_CHECK(scores.cols() == components.rows());
  return (scores * components).rowwise() + mean.transpose();
}

Pca FitPca(const Eigen::Ref<const Eigen::MatrixXd>& samples, const PcaOptions& options) {
  options.Check();
  if (samples.rows() < 2)
    throw Error("PCA needs at least 2 frames, got " + std::to_string(samples.rows()));
  if (!samples.allFinite()) throw Error("PCA: samples must be finite (drop frames with missing values first)");
  Pca pca;
  pca.mean = samples.colwise().mean();
  const Eigen::MatrixXd centred = samples.rowwise() - pca.mean.transpose();
  const Eigen::MatrixXd covariance = centred.transpose() * centred / static_cast<double>(samples.rows() - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
  if (solver.info() != Eigen::Success) throw Error("PCA: the eigen-decomposition did not converge");
  const Eigen::Index d = samples.cols();
  // Eigen sorts ascending; reverse, and clamp the round-off negatives of a singular covariance.
  pca.explained_variance = solver.eigenvalues().reverse().cwiseMax(0.0);
  const double total = pca.explained_variance.sum();
  if (!(total > 0.0)) throw Error("PCA: all frames are identical (no variance to model)");
  pca.explained_variance_ratio = pca.explained_variance / total;
  int k = static_cast<int>(std::min<Eigen::Index>(options.components, d));
  if (options.variance) {
    double share = 0.0;
    k = 0;
    while (k < d && share < *options.variance - 1e-12) share += pca.explained_variance_ratio[k++];
  }
  pca.components.resize(k, d);
  for (int i = 0; i < k; ++i) {
    Eigen::VectorXd v = solver.eigenvectors().col(d - 1 - i);
    Eigen::Index largest = 0;
    v.cwiseAbs().maxCoeff(&largest);
    if (v[largest] < 0) v = -v;
    pca.components.row(i) = v.transpose();
  }
  return pca;
}

}  // namespace facecap::train
