#include "prep/gap_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/options.h"

namespace facecap::prep {

void GapFillOptions::Check() const {
  CheckOption(std::isfinite(pchip_max_gap_s) && pchip_max_gap_s >= 0, "gap_fill", "pchip_max_gap_s",
              pchip_max_gap_s, "must be >= 0");
  CheckOption(std::isfinite(max_gap_s) && max_gap_s >= 0, "gap_fill", "max_gap_s", max_gap_s, "must be >= 0");
  CheckOption(max_gap_s >= pchip_max_gap_s, "gap_fill", "max_gap_s", max_gap_s, "must be >= pchip_max_gap_s");
  CheckOption(method == Method::kAuto || method == Method::kPchip || method == Method::kCorrelation, "gap_fill",
              "method", static_cast<int>(method), "must be kAuto, kPchip or kCorrelation");
  CheckOption(pca_components >= 0, "gap_fill", "pca_components", pca_components, "must be >= 0 (0 = by variance)");
  CheckOption(pca_variance > 0 && pca_variance <= 1, "gap_fill", "pca_variance", pca_variance, "must be in (0, 1]");
  CheckOption(min_complete_frames >= 2, "gap_fill", "min_complete_frames", min_complete_frames, "must be >= 2");
}

// ------------------------------------------------------------------------------------------------
// PCHIP

namespace {

double Sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

// Shape-preserving one-sided three-point end slope (Moler, "Numerical Computing with MATLAB").
double EndSlope(double h0, double h1, double d0, double d1) {
  double d = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
  if (Sign(d) != Sign(d0)) return 0.0;
  if (Sign(d0) != Sign(d1) && std::abs(d) > std::abs(3 * d0)) return 3 * d0;
  return d;
}

}  // namespace

std::vector<double> Pchip(std::span<const double> t, std::span<const double> y, std::span<const double> t_query) {
  FACECAP_CHECK(t.size() == y.size() && !t.empty());
  const std::size_t n = t.size();
  std::vector<double> out(t_query.size());
  if (n == 1) {
    std::fill(out.begin(), out.end(), y[0]);
    return out;
  }
  std::vector<double> h(n - 1), delta(n - 1), slope(n);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = t[k + 1] - t[k];
    FACECAP_CHECK(h[k] > 0);
    delta[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (n == 2) {
    slope[0] = slope[1] = delta[0];
  } else {
    for (std::size_t k = 1; k + 1 < n; ++k) {
      // Fritsch–Carlson: zero slope at local extrema, else the weighted harmonic mean of the secants,
      // which keeps every piece monotone between its data points.
      if (Sign(delta[k - 1]) * Sign(delta[k]) <= 0) {
        slope[k] = 0.0;
      } else {
        const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
        slope[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
      }
    }
    slope[0] = EndSlope(h[0], h[1], delta[0], delta[1]);
    slope[n - 1] = EndSlope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
  }
  for (std::size_t q = 0; q < t_query.size(); ++q) {
    const double tq = t_query[q];
    // The piece holding tq (end pieces extrapolate).
    std::size_t k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), tq) - t.begin());
    k = std::clamp<std::size_t>(k == 0 ? 0 : k - 1, 0, n - 2);
    const double s = (tq - t[k]) / h[k];
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    out[q] = h00 * y[k] + h10 * h[k] * slope[k] + h01 * y[k + 1] + h11 * h[k] * slope[k + 1];
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// The stage

namespace {

using Eigen::Index;
constexpr int kPchipAnchors = 3;     // usable samples either side a PCHIP fill passes through
constexpr int kResidualAnchors = 5;  // samples either side the PCA residual is averaged over  // usable samples either side a gap uses (PCHIP points, PCA residuals)

// The frame worked on, in double, with a usable mask (present and not kInvalid). Fills are
// computed from this snapshot only, so the result does not depend on the order gaps are visited.
struct Data {
  Index frames = 0;
  int markers = 0;
  Eigen::MatrixXd x;                 // frames × 3·markers, mm
  std::vector<std::uint8_t> usable;  // frames × markers
  std::vector<std::uint8_t> fillable;  // missing and not kInvalid
  bool Usable(Index f, int m) const { return usable[static_cast<std::size_t>(f * markers + m)] != 0; }
  bool Fillable(Index f, int m) const { return fillable[static_cast<std::size_t>(f * markers + m)] != 0; }
};

Data Load(const core::Take& take) {
  Data d;
  d.frames = take.frame_count();
  d.markers = take.marker_count();
  d.x = take.positions.cast<double>();
  d.usable.resize(static_cast<std::size_t>(d.frames * d.markers));
  d.fillable.resize(d.usable.size());
  for (Index f = 0; f < d.frames; ++f)
    for (int m = 0; m < d.markers; ++m) {
      const bool present = take.IsPresent(f, m);
      const bool invalid = (take.flags(f, m) & core::kInvalid) != 0;
      d.usable[static_cast<std::size_t>(f * d.markers + m)] = present && !invalid;
      d.fillable[static_cast<std::size_t>(f * d.markers + m)] = !present && !invalid;
    }
  return d;
}

struct Gap {
  int marker = 0;
  Index first = 0, count = 0;  // frames [first, first + count) are not usable
};

// Up to `count` consecutive usable frames right before `first` (ascending) or right after `end`.
std::vector<Index> AnchorsBefore(const Data& d, int m, Index first, int count) {
  std::vector<Index> frames;
  for (Index f = first - 1; f >= 0 && static_cast<int>(frames.size()) < count && d.Usable(f, m); --f)
    frames.push_back(f);
  std::reverse(frames.begin(), frames.end());
  return frames;
}
std::vector<Index> AnchorsAfter(const Data& d, int m, Index end, int count) {
  std::vector<Index> frames;
  for (Index f = end; f < d.frames && static_cast<int>(frames.size()) < count && d.Usable(f, m); ++f)
    frames.push_back(f);
  return frames;
}

std::vector<Index> FillableFrames(const Data& d, const Gap& gap) {
  std::vector<Index> frames;
  for (Index f = gap.first; f < gap.first + gap.count; ++f)
    if (d.Fillable(f, gap.marker)) frames.push_back(f);
  return frames;
}

// Values for `frames` (rows) × xyz; false when the gap has no anchor on a side.
bool FillPchip(const Data& d, const Gap& gap, const std::vector<Index>& frames, Eigen::MatrixX3d& out) {
  const auto before = AnchorsBefore(d, gap.marker, gap.first, kPchipAnchors);
  const auto after = AnchorsAfter(d, gap.marker, gap.first + gap.count, kPchipAnchors);
  if (before.empty() || after.empty()) return false;
  std::vector<double> t, tq(frames.begin(), frames.end()), y;
  for (Index f : before) t.push_back(static_cast<double>(f));
  for (Index f : after) t.push_back(static_cast<double>(f));
  out.resize(static_cast<Index>(frames.size()), 3);
  for (int c = 0; c < 3; ++c) {
    y.clear();
    for (Index f : before) y.push_back(d.x(f, 3 * gap.marker + c));
    for (Index f : after) y.push_back(d.x(f, 3 * gap.marker + c));
    const auto values = Pchip(t, y, tq);
    for (std::size_t i = 0; i < values.size(); ++i) out(static_cast<Index>(i), c) = values[i];
  }
  return true;
}

// PCA of the complete frames, used as a probabilistic-PCA model: x = mean + V·z + noise with
// z ~ N(0, Λ) and isotropic noise σ² (the mean of the discarded eigenvalues).
class PcaModel {
 public:
  bool Build(const Data& d, const GapFillOptions& options) {
    std::vector<Index> complete;
    for (Index f = 0; f < d.frames; ++f) {
      bool all = true;
      for (int m = 0; m < d.markers && all; ++m) all = d.Usable(f, m);
      if (all) complete.push_back(f);
    }
    complete_frames_ = static_cast<int>(complete.size());
    const Index dims = 3 * d.markers;
    if (complete_frames_ < options.min_complete_frames || complete_frames_ < 3 || d.markers < 2) return false;
    Eigen::MatrixXd sample(static_cast<Index>(complete.size()), dims);
    for (std::size_t i = 0; i < complete.size(); ++i) sample.row(static_cast<Index>(i)) = d.x.row(complete[i]);
    mean_ = sample.colwise().mean().transpose();
    sample.rowwise() -= mean_.transpose();
    const Eigen::MatrixXd covariance = (sample.transpose() * sample) / static_cast<double>(sample.rows() - 1);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance);
    if (eig.info() != Eigen::Success) return false;
    // Eigen sorts ascending; take them largest first.
    const Eigen::VectorXd lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
    const double total = lambda.sum();
    if (!(total > 0)) return false;
    const Index max_k = std::min<Index>(dims, sample.rows() - 1);
    Index k = options.pca_components;
    if (k == 0) {
      double cumulative = 0;
      while (k < max_k && cumulative < options.pca_variance * total) cumulative += lambda(k++);
    }
    k = std::clamp<Index>(k, 1, max_k);
    components_ = static_cast<int>(k);
    v_ = eig.eigenvectors().rowwise().reverse().leftCols(k);
    const double discarded = k < dims ? lambda.tail(dims - k).mean() : 0.0;
    // Floor σ² so the posterior stays well conditioned when the kept components explain all.
    const double sigma2 = std::max(discarded, 1e-9 * lambda(0));
    ridge_ = (sigma2 / lambda.head(k).array().max(1e-12 * lambda(0))).matrix();
    return true;
  }

  // Marker `m` at frame `f` from the usable markers of `f` other than `m` (the conditional mean).
  // False when fewer than half of the other markers are usable there.
  bool Predict(const Data& d, Index f, int m, Eigen::Vector3d& out) const {
    const Index k = v_.cols();
    // V is orthonormal, so Vₒᵀ·Vₒ = I − (the unobserved rows' part): only the few missing rows cost.
    Eigen::MatrixXd a = Eigen::MatrixXd::Identity(k, k);
    a.diagonal() += ridge_;
    for (int j = 0; j < d.markers; ++j)
      if (j == m || !d.Usable(f, j))
        for (int c = 0; c < 3; ++c) a.noalias() -= v_.row(3 * j + c).transpose() * v_.row(3 * j + c);
    return Solve(a.ldlt(), d, f, m, out);
  }

  // The system Predict solves for marker `m` at a frame where every other marker is usable: the
  // same at all such frames, so MethodChooser factors it once (PredictComplete gives Predict's
  // result there bit for bit: the same matrix, built in the same order).
  Eigen::LDLT<Eigen::MatrixXd> CompleteFrameSystem(int m) const {
    Eigen::MatrixXd a = Eigen::MatrixXd::Identity(v_.cols(), v_.cols());
    a.diagonal() += ridge_;
    for (int c = 0; c < 3; ++c) a.noalias() -= v_.row(3 * m + c).transpose() * v_.row(3 * m + c);
    return a.ldlt();
  }
  // Predict at a frame where every marker other than `m` is usable, with CompleteFrameSystem(m).
  bool PredictComplete(const Eigen::LDLT<Eigen::MatrixXd>& system, const Data& d, Index f, int m,
                       Eigen::Vector3d& out) const {
    return Solve(system, d, f, m, out);
  }

  int components() const { return components_; }
  int complete_frames() const { return complete_frames_; }

 private:
  // The conditional mean from the factored system and the usable markers of `f` other than `m`.
  bool Solve(const Eigen::LDLT<Eigen::MatrixXd>& system, const Data& d, Index f, int m, Eigen::Vector3d& out) const {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(v_.cols());
    int observed = 0;
    for (int j = 0; j < d.markers; ++j) {
      if (j == m || !d.Usable(f, j)) continue;
      for (int c = 0; c < 3; ++c) b.noalias() += v_.row(3 * j + c).transpose() * (d.x(f, 3 * j + c) - mean_(3 * j + c));
      ++observed;
    }
    if (2 * observed < d.markers - 1) return false;
    const Eigen::VectorXd z = system.solve(b);
    out = mean_.segment<3>(3 * m) + v_.middleRows(3 * m, 3) * z;
    return out.allFinite();
  }

  Eigen::VectorXd mean_;
  // dims × k principal directions, row-major: Predict walks it one coordinate (row) at a time.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> v_;
  Eigen::VectorXd ridge_;   // σ² / λᵢ
  int components_ = 0;
  int complete_frames_ = 0;
};

// Correlation fill: the PCA prediction plus the prediction's residual at the anchors, blended
// linearly across the gap so the fill meets the measured samples without a step.
bool FillCorrelation(const Data& d, const PcaModel& pca, const Gap& gap, const std::vector<Index>& frames,
                     Eigen::MatrixX3d& out) {
  const int m = gap.marker;
  const auto residual = [&](const std::vector<Index>& anchors, Eigen::Vector3d& mean) {
    mean.setZero();
    int used = 0;
    for (Index f : anchors) {
      Eigen::Vector3d predicted;
      if (!pca.Predict(d, f, m, predicted)) continue;
      mean += d.x.row(f).segment<3>(3 * m).transpose() - predicted;
      ++used;
    }
    if (used > 0) mean /= used;
    return used > 0;
  };
  Eigen::Vector3d before, after;
  if (!residual(AnchorsBefore(d, m, gap.first, kResidualAnchors), before) ||
      !residual(AnchorsAfter(d, m, gap.first + gap.count, kResidualAnchors), after))
    return false;
  const double t0 = static_cast<double>(gap.first - 1), t1 = static_cast<double>(gap.first + gap.count);
  out.resize(static_cast<Index>(frames.size()), 3);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Eigen::Vector3d predicted;
    if (!pca.Predict(d, frames[i], m, predicted)) return false;
    const double w = (static_cast<double>(frames[i]) - t0) / (t1 - t0);
    out.row(static_cast<Index>(i)) = (predicted + (1 - w) * before + w * after).transpose();
  }
  return true;
}

// Whether the correlation fill of marker `m` should beat PCHIP on a gap of `frames`: compares, on
// the complete frames, how far the PCA residual and the raw trajectory each stray from the
// midpoint of their values half a gap either side (the error a blend across such a gap leaves).
// Markers the others do not predict (uncorrelated sets) keep PCHIP for short gaps this way.
class MethodChooser {
 public:
  MethodChooser(const Data& d, const PcaModel& pca) : d_(d), pca_(pca), residuals_(static_cast<std::size_t>(d.markers)) {}

  bool CorrelationBetter(int m, Index frames) {
    std::vector<Eigen::Vector3d>& r = residuals_[static_cast<std::size_t>(m)];
    if (r.empty()) {
      r.assign(static_cast<std::size_t>(d_.frames), Eigen::Vector3d::Constant(kNaN));
      const Eigen::LDLT<Eigen::MatrixXd> system = pca_.CompleteFrameSystem(m);
      for (Index f = 0; f < d_.frames; ++f) {
        bool complete = true;
        for (int j = 0; j < d_.markers && complete; ++j) complete = d_.Usable(f, j);
        Eigen::Vector3d predicted;
        if (complete && pca_.PredictComplete(system, d_, f, m, predicted))
          r[static_cast<std::size_t>(f)] = d_.x.row(f).segment<3>(3 * m).transpose() - predicted;
      }
    }
    const Index h = std::max<Index>(1, (frames + 1) / 2);
    double corr2 = 0, raw2 = 0;
    int n = 0;
    for (Index f = h; f + h < d_.frames; ++f) {
      const auto& a = r[static_cast<std::size_t>(f - h)];
      const auto& b = r[static_cast<std::size_t>(f)];
      const auto& c = r[static_cast<std::size_t>(f + h)];
      if (!a.allFinite() || !b.allFinite() || !c.allFinite()) continue;
      corr2 += (b - 0.5 * (a + c)).squaredNorm();
      const auto x = [&](Index g) { return d_.x.row(g).segment<3>(3 * m).transpose(); };
      raw2 += (x(f) - 0.5 * (x(f - h) + x(f + h))).squaredNorm();
      ++n;
    }
    return n >= 10 && corr2 < raw2;
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const Data& d_;
  const PcaModel& pca_;
  std::vector<std::vector<Eigen::Vector3d>> residuals_;  // per marker, per frame (NaN off complete)
};

Index FramesFor(double seconds, double rate_hz) {
  // A gap of n frames lasts n / rate; the epsilon keeps 0.1 s at 60 Hz at 6 frames.
  return static_cast<Index>(std::floor(seconds * rate_hz + 1e-6));
}

bool PoseValid(const PrepTake& take, Index f) {
  return take.head_pose.rows() > f && take.head_pose.cols() == 12 && take.head_pose.row(f).allFinite();
}

void MarkFilled(core::Take& take, Index f, int m, const Eigen::Vector3d& value) {
  take.Position(f, m) = value.cast<float>();
  take.flags(f, m) = static_cast<std::uint8_t>((take.flags(f, m) & ~core::kMeasured) | core::kFilled);
}

}  // namespace

GapFillSummary RunGapFill(PrepTake& take, const SessionContext& context, const GapFillOptions& options) {
  (void)context;  // the fill needs nothing session-wide: correlations are learnt per take
  options.Check();
  GapFillSummary summary;
  summary.head_frame = take.head.has_value();
  core::Take& work = take.head ? *take.head : take.lab;
  const std::string where = "take " + take.id + ", gap fill: ";
  if (!(work.rate_hz > 0)) throw Error(where + "the take has no frame rate; set rate_hz before filling gaps");
  if (take.head && (take.head->frame_count() != take.lab.frame_count() ||
                    take.head->marker_count() != take.lab.marker_count()))
    throw Error(where + "the head-frame markers do not match the lab markers in shape; rerun the head frame stage");

  const Data d = Load(work);
  const Index pchip_max = FramesFor(options.pchip_max_gap_s, work.rate_hz);
  const Index long_max = FramesFor(options.max_gap_s, work.rate_hz);

  struct Fill {
    Gap gap;
    std::vector<Index> frames;
    Eigen::MatrixX3d values;
    bool correlation = false;
  };
  std::vector<Fill> fills;
  PcaModel pca;
  bool pca_tried = false, pca_ok = false;
  std::optional<MethodChooser> chooser;

  for (int m = 0; m < d.markers; ++m) {
    for (Index f = 0; f < d.frames;) {
      if (d.Usable(f, m)) {
        ++f;
        continue;
      }
      Gap gap{m, f, 0};
      while (f < d.frames && !d.Usable(f, m)) ++f;
      gap.count = f - gap.first;
      std::vector<Index> frames = FillableFrames(d, gap);
      if (frames.empty()) continue;  // only kInvalid samples: nothing to fill
      ++summary.gaps;
      const bool edge = gap.first == 0 || gap.first + gap.count == d.frames;
      if (edge || gap.count > long_max) {
        summary.left_missing += static_cast<std::int64_t>(frames.size());
        continue;
      }
      const bool is_short = gap.count <= pchip_max;
      const bool want_correlation = options.method != GapFillOptions::Method::kPchip;
      Fill fill{gap, std::move(frames), {}, false};
      if (want_correlation) {
        if (!pca_tried) {
          pca_ok = pca.Build(d, options);
          pca_tried = true;
          if (pca_ok) chooser.emplace(d, pca);
        }
        // kAuto: a short gap takes the correlation fill only where it is expected to do better.
        const bool try_it = pca_ok && (options.method == GapFillOptions::Method::kCorrelation || !is_short ||
                                       chooser->CorrelationBetter(m, gap.count));
        fill.correlation = try_it && FillCorrelation(d, pca, gap, fill.frames, fill.values);
        if (!fill.correlation && (options.method == GapFillOptions::Method::kCorrelation || !is_short))
          ++summary.correlation_fallbacks;
      }
      if (!fill.correlation && !FillPchip(d, gap, fill.frames, fill.values)) {
        summary.left_missing += static_cast<std::int64_t>(fill.frames.size());
        continue;
      }
      fills.push_back(std::move(fill));
    }
  }

  for (const Fill& fill : fills) {
    const int m = fill.gap.marker;
    for (std::size_t i = 0; i < fill.frames.size(); ++i) {
      const Index f = fill.frames[i];
      const Eigen::Vector3d value = fill.values.row(static_cast<Index>(i)).transpose();
      MarkFilled(work, f, m, value);
      if (take.head && PoseValid(take, f) && !take.lab.IsPresent(f, m) && !(take.lab.flags(f, m) & core::kInvalid)) {
        const auto pose = take.head_pose.row(f);
        Eigen::Matrix3d lab_from_head_r;
        lab_from_head_r << pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), pose(6), pose(7), pose(8);
        const Eigen::Vector3d t(pose(9), pose(10), pose(11));
        MarkFilled(take.lab, f, m, lab_from_head_r * value + t);
        ++summary.lab_filled_samples;
      }
    }
    const auto n = static_cast<std::int64_t>(fill.frames.size());
    summary.filled_samples += n;
    (fill.correlation ? summary.filled_by_correlation : summary.filled_by_pchip) += n;
    ++summary.gaps_filled;
  }
  summary.pca_components = pca_ok ? pca.components() : 0;
  summary.complete_frames = pca_tried ? pca.complete_frames() : 0;
  const std::int64_t fillable = summary.filled_samples + summary.left_missing;
  summary.filled_fraction = fillable > 0 ? static_cast<double>(summary.filled_samples) / static_cast<double>(fillable) : 1.0;

  take.AddHistory(core::Stage::kGaps, {{"frame", summary.head_frame ? "head" : "lab"},
                               {"gaps", summary.gaps},
                               {"gaps_filled", summary.gaps_filled},
                               {"filled_samples", summary.filled_samples},
                               {"filled_by_pchip", summary.filled_by_pchip},
                               {"filled_by_correlation", summary.filled_by_correlation},
                               {"correlation_fallbacks", summary.correlation_fallbacks},
                               {"left_missing", summary.left_missing},
                               {"pca_components", summary.pca_components},
                               {"pchip_max_gap_s", options.pchip_max_gap_s},
                               {"max_gap_s", options.max_gap_s}});
  return summary;
}

}  // namespace facecap::prep
