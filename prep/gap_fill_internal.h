#pragma once
// Internals of the gap filler (prep/gap_fill.h), shared by its parts: the take as the filler sees
// it (Data), a view of it with one gap's pattern of missing samples laid over another place
// (validation), and the fill methods. Not a public header: only prep/gap_fill*.cpp include it.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "core/take.h"

namespace facecap::prep::gap_internal {

using Eigen::Index;

inline constexpr int kPchipAnchors = 3;     // usable samples either side a PCHIP fill passes through
inline constexpr int kResidualAnchors = 5;  // samples either side a model's edge residual is averaged over

// The frame worked on, in double, with a usable mask (present and not kInvalid). Fills are
// computed from this snapshot only, so the result does not depend on the order gaps are visited.
struct Data {
  Index frames = 0;
  int markers = 0;
  Eigen::MatrixXd x;                     // frames × 3·markers, mm
  std::vector<std::uint8_t> usable;      // frames × markers
  std::vector<std::uint8_t> fillable;    // missing and not kInvalid
  bool Usable(Index f, int m) const { return usable[static_cast<std::size_t>(f * markers + m)] != 0; }
  bool Fillable(Index f, int m) const { return fillable[static_cast<std::size_t>(f * markers + m)] != 0; }
  Eigen::Vector3d At(Index f, int m) const { return x.row(f).segment<3>(3 * m).transpose(); }
};
Data Load(const core::Take& take);

struct Gap {
  int marker = 0;
  Index first = 0, count = 0;  // frames [first, first + count) are not usable for `marker`
  Index end() const { return first + count; }
};

// The data as one fill sees it. For the take's own gaps it is the data itself; for a validation gap
// the marker is hidden over [hidden.first, hidden.end()) and so is every other marker that was
// missing at the same offset in the real gap (`pattern`, count × markers, 1 = hidden), so the
// validation meets the same dropped frames and donor gaps as the gap it stands for.
struct View {
  const Data* data = nullptr;
  Gap hidden{-1, 0, 0};
  const std::vector<std::uint8_t>* pattern = nullptr;

  Index frames() const { return data->frames; }
  int markers() const { return data->markers; }
  bool Usable(Index f, int m) const {
    if (!data->Usable(f, m)) return false;
    if (f < hidden.first || f >= hidden.end()) return true;
    if (m == hidden.marker) return false;
    return !(pattern && (*pattern)[static_cast<std::size_t>((f - hidden.first) * data->markers + m)]);
  }
  Eigen::Vector3d At(Index f, int m) const { return data->At(f, m); }
};

// Up to `count` consecutive usable frames of `m` right before `first` (ascending) or from `end` on.
std::vector<Index> AnchorsBefore(const View& v, int m, Index first, int count);
std::vector<Index> AnchorsAfter(const View& v, int m, Index end, int count);

// A fill: values for every frame of the gap (rows), xyz in mm.
using Fill = Eigen::MatrixX3d;

// PCHIP through up to 3 usable samples either side; false without an anchor on each side.
bool FillPchip(const View& v, const Gap& gap, Fill& out);

// Rows of `pred` that are NaN (frames where the method had nothing to predict from, e.g. a dropped
// frame) are interpolated by PCHIP through the anchors and the predicted rows. False when fewer
// than half of the rows were predicted or an anchor side is missing.
bool CompleteByInterpolation(const View& v, const Gap& gap, Fill& pred);

// The frames near a gap that methods learn from: the gap ± max(window_s, 10 gap lengths).
struct Window {
  Index first = 0, end = 0;
};
Window WindowAround(const Data& d, const Gap& gap, double rate_hz, double window_s);

// Donors for the rigid and pattern fills, best first, ranked on the window's frames where the
// donor and the marker are both usable: rigid by the spread of their distance, pattern by the
// spread of their offset. Only markers usable at both anchors (gap.first − 1, gap.end()) qualify.
struct DonorRanking {
  std::vector<int> rigid;    // ascending distance spread
  std::vector<int> pattern;  // ascending offset spread
};
DonorRanking RankDonors(const Data& d, const Gap& gap, const Window& window);

// Rigid-body fill: the donors' rigid motion (Kabsch) from the last frame before the gap and from
// the first after it carries the marker, blended linearly in time. Needs >= 3 donors per frame.
bool FillRigid(const View& v, const Gap& gap, const std::vector<int>& donors, Fill& out);
// Pattern fill: the donor's trajectory plus the marker's offset from it, blended linearly from the
// offset before the gap to the offset after it.
bool FillPattern(const View& v, const Gap& gap, int donor, Fill& out);

// A PCA of the marker and its donors over the window's frames where all of them are usable (not
// only complete frames), used as a probabilistic-PCA model: the marker is the conditional mean
// given the donors present at a frame, with edge correction (the residual at up to 5 anchors a
// side blended linearly across the gap).
class LocalPca {
 public:
  // Chooses donors (markers usable in at least half of the gap's frames, dropping the least
  // available until at least `min_frames` training frames remain) and accumulates the sums.
  // False when no donor or too few frames remain.
  bool Prepare(const Data& d, const Gap& gap, const Window& window, int min_frames);
  // Fits the PCA on the training frames, leaving out those in `leave_out` (a validation gap).
  bool Fit(const Data& d, const Gap* leave_out);
  // Components that explain `variance` of the fitted PCA (at least 1).
  int ComponentsFor(double variance) const;
  // The fill of `gap` (in view `v`) with `k` components.
  bool FillGap(const View& v, const Gap& gap, int k, Fill& out);
  const std::vector<int>& donors() const { return donors_; }
  int training_frames() const { return static_cast<int>(training_.size()); }

 private:
  bool Predict(const View& v, Index f, int k, Eigen::Vector3d& out);

  int marker_ = 0;
  std::vector<int> donors_;      // markers besides marker_, model columns 3..
  std::vector<Index> training_;  // frames where marker_ and every donor are usable
  Eigen::VectorXd origin_;       // the first training row: sums are taken relative to it
  Eigen::VectorXd sum_;          // over training_: Σx and Σxxᵀ of the model columns (minus origin_)
  Eigen::MatrixXd sum_xx_;
  int fitted_frames_ = 0;
  Eigen::VectorXd mean_, lambda_;  // fitted: mean, eigenvalues descending
  Eigen::MatrixXd v_;              // dims × dims eigenvectors, descending
  // Factorised systems per (k, donors missing at the frame): a gap usually meets one or two.
  std::map<std::pair<int, std::vector<bool>>, Eigen::LDLT<Eigen::MatrixXd>> systems_;
};

}  // namespace facecap::prep::gap_internal
