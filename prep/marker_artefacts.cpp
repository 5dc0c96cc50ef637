#include "prep/marker_artefacts.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>

#include "core/options.h"
#include "prep/head_frame_fit.h"
#include "prep/median.h"

namespace facecap::prep {
namespace {

constexpr const char* kOwner = "marker_artefacts";
constexpr int kSide = 3;  // support samples on each side of a window
// A swap boundary's support samples may skip this many frames (dropped frames: nothing measured).
constexpr int kSwapSupportGap = 2;

// The cubic least-squares prediction of a window of L frames from kSide samples either side:
// `predict` (L × 2·kSide) gives the window from the supports, `residual` (2·kSide square) the
// supports' own misfit, `gain[t]` the prediction's noise gain for sample t of the window
// (sqrt(1 + Σ coefficients²): the sample's own noise plus the prediction's).
struct WindowFit {
  Eigen::MatrixXd predict, residual;
  std::vector<double> gain;
};

WindowFit MakeWindowFit(int length) {
  Eigen::MatrixXd design(2 * kSide, 4);
  std::vector<double> times;
  for (int k = kSide; k >= 1; --k) times.push_back(-k);
  for (int k = 0; k < kSide; ++k) times.push_back(length + k);
  const double centre = (length - 1) / 2.0, scale = length + kSide;  // conditioning only
  auto row = [&](double t) {
    const double u = (t - centre) / scale;
    return Eigen::RowVector4d(1, u, u * u, u * u * u);
  };
  for (int i = 0; i < 2 * kSide; ++i) design.row(i) = row(times[static_cast<std::size_t>(i)]);
  const Eigen::MatrixXd solve = (design.transpose() * design).ldlt().solve(design.transpose());  // 4 × 6
  WindowFit fit;
  fit.predict.resize(length, 2 * kSide);
  for (int t = 0; t < length; ++t) fit.predict.row(t) = row(t) * solve;
  fit.residual = Eigen::MatrixXd::Identity(2 * kSide, 2 * kSide) - design * solve;
  for (int t = 0; t < length; ++t) fit.gain.push_back(std::sqrt(1.0 + fit.predict.row(t).squaredNorm()));
  return fit;
}

// One marker's samples as doubles, with what the checks have decided so far.
struct Track {
  std::vector<Eigen::Vector3d> p;
  std::vector<char> present;
  double scale = 0;  // robust noise scale (mm, per axis)
};

struct Work {
  core::Take& take;
  std::vector<Track> tracks;
  std::int64_t frames = 0;
  std::vector<WindowFit> fits;  // by window length − 1
  double take_scale = 0;

  const WindowFit& Fit(int length) {
    while (static_cast<int>(fits.size()) < length) fits.push_back(MakeWindowFit(static_cast<int>(fits.size()) + 1));
    return fits[static_cast<std::size_t>(length - 1)];
  }
  void Load() {
    frames = take.frame_count();
    tracks.resize(static_cast<std::size_t>(take.marker_count()));
    for (int m = 0; m < take.marker_count(); ++m) {
      Track& track = tracks[static_cast<std::size_t>(m)];
      track.p.resize(static_cast<std::size_t>(frames));
      track.present.assign(static_cast<std::size_t>(frames), 0);
      for (std::int64_t f = 0; f < frames; ++f) {
        const Eigen::Vector3d v = take.Position(f, m).cast<double>();
        const bool finite = v.allFinite() && take.IsPresent(f, m);
        track.present[static_cast<std::size_t>(f)] = finite;
        track.p[static_cast<std::size_t>(f)] = finite ? v : Eigen::Vector3d::Zero();
      }
    }
  }
  bool Present(int m, std::int64_t f) const {
    return f >= 0 && f < frames && tracks[static_cast<std::size_t>(m)].present[static_cast<std::size_t>(f)];
  }
  const Eigen::Vector3d& P(int m, std::int64_t f) const {
    return tracks[static_cast<std::size_t>(m)].p[static_cast<std::size_t>(f)];
  }
  double Scale(int m) const { return std::max(tracks[static_cast<std::size_t>(m)].scale, take_scale); }

  // The window [first, first + length) of marker m predicted from its supports; false when a
  // support is missing. `support_rms` is the supports' own misfit (mm per axis, 2 degrees of freedom).
  bool Predict(int m, std::int64_t first, int length, std::vector<Eigen::Vector3d>& prediction, double& support_rms) {
    Eigen::Matrix<double, 2 * kSide, 3> support;
    for (int k = 0; k < 2 * kSide; ++k) {
      const std::int64_t f = k < kSide ? first - kSide + k : first + length + (k - kSide);
      if (!Present(m, f)) return false;
      support.row(k) = P(m, f).transpose();
    }
    const WindowFit& fit = Fit(length);
    const Eigen::MatrixXd window = fit.predict * support;
    prediction.resize(static_cast<std::size_t>(length));
    for (int t = 0; t < length; ++t) prediction[static_cast<std::size_t>(t)] = window.row(t).transpose();
    support_rms = std::sqrt((fit.residual * support).squaredNorm() / (2.0 * 3.0));
    return true;
  }
  void Store(int m, std::int64_t f) { take.Position(f, m) = P(m, f).cast<float>(); }
  // Exchanges the labels of markers i and j over frames [first, end), in the tracks and the take
  // (positions, residuals, camera masks, flags); returns the samples that moved.
  std::int64_t Exchange(int i, int j, std::int64_t first, std::int64_t end) {
    Track& ti = tracks[static_cast<std::size_t>(i)];
    Track& tj = tracks[static_cast<std::size_t>(j)];
    std::int64_t moved = 0;
    for (std::int64_t f = first; f < end; ++f) {
      const auto k = static_cast<std::size_t>(f);
      std::swap(ti.p[k], tj.p[k]);
      std::swap(ti.present[k], tj.present[k]);
      take.ExchangeSamples(f, i, j);
      moved += (ti.present[k] ? 1 : 0) + (tj.present[k] ? 1 : 0);
    }
    return moved;
  }
};

double Median(std::vector<double> values) { return UpperMedian(std::move(values), 0.0); }

void EstimateScales(Work& work) {
  std::vector<double> scales;
  std::vector<Eigen::Vector3d> prediction;
  const double gain = work.Fit(1).gain[0];
  for (int m = 0; m < static_cast<int>(work.tracks.size()); ++m) {
    std::vector<double> deviations;
    for (std::int64_t f = 0; f < work.frames; ++f) {
      double support_rms = 0;
      if (!work.Present(m, f) || !work.Predict(m, f, 1, prediction, support_rms)) continue;
      for (int axis = 0; axis < 3; ++axis) deviations.push_back(std::abs(work.P(m, f)[axis] - prediction[0][axis]));
    }
    if (deviations.size() < 30) continue;  // too few to say: the take-wide scale stands in
    work.tracks[static_cast<std::size_t>(m)].scale = 1.4826 * Median(deviations) / gain;
    scales.push_back(work.tracks[static_cast<std::size_t>(m)].scale);
  }
  work.take_scale = Median(scales);
}

// The rigid motion that best carries `from` onto `to` over the markers present in both, refitted
// without the markers that move on the face (fast lips) as they do not follow it; false when
// fewer than 4 markers, or fewer than `min_share` of those present, agree.
bool CommonMotion(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                  const std::vector<double>& tolerance, double min_share, detail::RigidFit& fit) {
  if (from.size() < 4) return false;
  std::vector<int> active(from.size());
  for (std::size_t i = 0; i < active.size(); ++i) active[i] = static_cast<int>(i);
  fit = detail::FitRigid(from, to, active);
  for (int round = 0; round < 2; ++round) {
    std::vector<int> inliers;
    for (int i : active)
      if ((fit.rotation * from[static_cast<std::size_t>(i)] + fit.translation - to[static_cast<std::size_t>(i)]).norm() <
          tolerance[static_cast<std::size_t>(i)])
        inliers.push_back(i);
    if (inliers.size() < 4) return false;
    fit = detail::FitRigid(from, to, inliers);
    active = inliers;
  }
  return static_cast<double>(active.size()) >= min_share * static_cast<double>(from.size());
}

// Where a motion moves four points about `centre` (a 12-vector, mm): rotation and translation in
// the units the thresholds are in.
Eigen::Matrix<double, 12, 1> MotionSignature(const detail::RigidFit& fit, const Eigen::Vector3d& centre) {
  constexpr double kArm = 50.0;  // mm, about a face's half-size
  Eigen::Matrix<double, 12, 1> v;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector3d q = centre;
    if (k > 0) q[k - 1] += kArm;
    v.segment<3>(3 * k) = fit.rotation * q + fit.translation - q;
  }
  return v;
}

// 1. Whole-face jumps. The motion of the whole marker set from each frame to the next is the
// head's, smooth; a jump of L frames adds a step there at its first frame and the opposite step
// L frames later. Steps are found against the running median of the frame-to-frame motions, and
// paired; the common motion of the frames between is then measured against the trajectories'
// own predictions from outside the window and removed.
void FindJumps(Work& work, const MarkerArtefactOptions& options, MarkerArtefactSummary& summary) {
  const int markers = static_cast<int>(work.tracks.size());
  const std::int64_t frames = work.frames;
  using Signature = Eigen::Matrix<double, 12, 1>;
  std::vector<Signature> step(static_cast<std::size_t>(frames), Signature::Constant(std::nan("")));
  for (std::int64_t f = 1; f < frames; ++f) {
    std::vector<Eigen::Vector3d> from, to;
    std::vector<double> tolerance;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int m = 0; m < markers; ++m) {
      if (!work.Present(m, f - 1) || !work.Present(m, f)) continue;
      from.push_back(work.P(m, f - 1));
      to.push_back(work.P(m, f));
      centre += from.back();
      // A frame's step is the head's plus the marker's own movement on the face (lips: mm).
      tolerance.push_back(std::max(1.0, options.spike_k * work.Scale(m)));
    }
    detail::RigidFit fit;
    if (!CommonMotion(from, to, tolerance, options.jump_min_share, fit)) continue;
    step[static_cast<std::size_t>(f)] = MotionSignature(fit, centre / static_cast<double>(from.size()));
  }
  // Each step against the median of its neighbours (a window wide enough that a jump's two steps
  // are a minority in it).
  const std::int64_t half = options.jump_max_frames + kSide;
  std::vector<Signature> excess(static_cast<std::size_t>(frames), Signature::Constant(std::nan("")));
  std::vector<double> sizes;
  for (std::int64_t f = 1; f < frames; ++f) {
    if (std::isnan(step[static_cast<std::size_t>(f)][0])) continue;
    Signature median;
    for (int c = 0; c < 12; ++c) {
      std::vector<double> values;
      for (std::int64_t g = std::max<std::int64_t>(1, f - half); g <= std::min(frames - 1, f + half); ++g)
        if (!std::isnan(step[static_cast<std::size_t>(g)][c])) values.push_back(step[static_cast<std::size_t>(g)][c]);
      median[c] = Median(values);
    }
    excess[static_cast<std::size_t>(f)] = step[static_cast<std::size_t>(f)] - median;
    sizes.push_back(excess[static_cast<std::size_t>(f)].norm() / 2);  // RMS over the four points
  }
  if (sizes.size() < 10) return;
  const double scale = 1.4826 * Median(sizes);
  const double threshold = std::max(options.jump_min_mm, options.jump_k * scale);
  auto size_at = [&](std::int64_t f) {
    const Signature& e = excess[static_cast<std::size_t>(f)];
    return std::isnan(e[0]) ? 0.0 : e.norm() / 2;
  };
  std::vector<Eigen::Vector3d> prediction;
  for (std::int64_t first = 1; first < frames; ++first) {
    if (size_at(first) < threshold) continue;
    for (int length = 1; length <= options.jump_max_frames && first + length < frames; ++length) {
      const std::int64_t back = first + length;
      if (size_at(back) < threshold) continue;
      // The step back undoes the step in (a calibration bump returns).
      const double mismatch = (excess[static_cast<std::size_t>(first)] + excess[static_cast<std::size_t>(back)]).norm() / 2;
      if (mismatch > 0.5 * std::max(size_at(first), size_at(back))) continue;
      // The common motion of each frame of the window against the predictions from outside it.
      std::vector<std::vector<Eigen::Vector3d>> predicted(static_cast<std::size_t>(markers));
      for (int m = 0; m < markers; ++m) {
        double support_rms = 0;
        if (work.Predict(m, first, length, prediction, support_rms) && support_rms <= options.support_k * work.Scale(m))
          predicted[static_cast<std::size_t>(m)] = prediction;
      }
      std::vector<detail::RigidFit> motions;
      double largest = 0;
      for (int t = 0; t < length; ++t) {
        std::vector<Eigen::Vector3d> model, measured;
        std::vector<double> tolerance;
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        for (int m = 0; m < markers; ++m) {
          if (predicted[static_cast<std::size_t>(m)].empty() || !work.Present(m, first + t)) continue;
          model.push_back(predicted[static_cast<std::size_t>(m)][static_cast<std::size_t>(t)]);
          measured.push_back(work.P(m, first + t));
          centre += model.back();
          tolerance.push_back(std::max(1.0, options.spike_k * work.Scale(m) * work.Fit(length).gain[static_cast<std::size_t>(t)]));
        }
        detail::RigidFit fit;
        if (model.empty()) {  // a dropped frame inside the jump: nothing there to correct
          motions.push_back({Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 0.0});
          continue;
        }
        if (!CommonMotion(model, measured, tolerance, options.jump_min_share, fit)) break;
        largest = std::max(largest, MotionSignature(fit, centre / static_cast<double>(model.size())).norm() / 2);
        motions.push_back(fit);
      }
      if (static_cast<int>(motions.size()) != length) continue;
      for (int t = 0; t < length; ++t) {
        const detail::RigidFit& motion = motions[static_cast<std::size_t>(t)];
        for (int m = 0; m < markers; ++m) {
          if (!work.Present(m, first + t)) continue;
          Eigen::Vector3d& p = work.tracks[static_cast<std::size_t>(m)].p[static_cast<std::size_t>(first + t)];
          p = motion.rotation.transpose() * (p - motion.translation);
          work.Store(m, first + t);
          ++summary.changed_samples;
        }
      }
      summary.found.push_back({"jump", first, length, {}, largest});
      ++summary.jumps;
      summary.jump_frames += length;
      first = back;
      break;
    }
  }
}

// 2. Label swaps between pairs.
void FindSwaps(Work& work, const MarkerArtefactOptions& options, MarkerArtefactSummary& summary) {
  const int markers = static_cast<int>(work.tracks.size());
  for (int i = 0; i < markers; ++i)
    for (int j = i + 1; j < markers; ++j) {
      auto both = [&](std::int64_t f) { return f >= 0 && f < work.frames && work.Present(i, f) && work.Present(j, f); };
      // The frame with both markers nearest to `from` in direction `step`, at most kSwapSupportGap
      // frames on: a frame where either is missing (a dropped frame, a one-frame gap) is stepped
      // over, so a swap that starts or ends there still shows its boundary; -1 when there is none.
      auto next_both = [&](std::int64_t from, int step) {
        for (std::int64_t f = from, n = 0; n <= kSwapSupportGap; f += step, ++n)
          if (both(f)) return f;
        return std::int64_t{-1};
      };
      const double margin = std::max(options.swap_margin_k * std::max(work.Scale(i), work.Scale(j)), options.swap_min_gain_mm);
      std::vector<std::pair<std::int64_t, double>> boundaries;  // first frame of the exchanged labels, smaller gain
      for (std::int64_t c = 1; c + 1 < work.frames; ++c) {
        // Samples a < b before the boundary, c < d from it on; without dropped frames b, a = c − 1, c − 2.
        if (!both(c)) continue;
        const std::int64_t d = next_both(c + 1, 1), b = next_both(c - 1, -1);
        if (d < 0 || b < 0) continue;
        const std::int64_t a = next_both(b - 1, -1);
        if (a < 0) continue;
        if ((work.P(i, c) - work.P(j, c)).norm() > options.swap_max_distance_mm) continue;
        // Constant-velocity predictions across the boundary: forwards to c, backwards to b.
        auto forward = [&](int m) {
          return Eigen::Vector3d(work.P(m, b) + (work.P(m, b) - work.P(m, a)) * (double(c - b) / double(b - a)));
        };
        auto backward = [&](int m) {
          return Eigen::Vector3d(work.P(m, c) + (work.P(m, c) - work.P(m, d)) * (double(c - b) / double(d - c)));
        };
        const Eigen::Vector3d fi = forward(i), fj = forward(j), bi = backward(i), bj = backward(j);
        const double keep_i = (work.P(i, c) - fi).norm() + (work.P(i, b) - bi).norm();
        const double keep_j = (work.P(j, c) - fj).norm() + (work.P(j, b) - bj).norm();
        const double exchange_i = (work.P(j, c) - fi).norm() + (work.P(i, b) - bj).norm();
        const double exchange_j = (work.P(i, c) - fj).norm() + (work.P(j, b) - bi).norm();
        const double gain = std::min(keep_i - exchange_i, keep_j - exchange_j);
        if (gain > margin) boundaries.emplace_back(c, gain);
      }
      if (boundaries.empty()) continue;
      // A true boundary turns the pair's relative vector round (i − j becomes j − i); one that
      // does not is not a swap boundary. Means over up to 10 frames each side, not past the
      // neighbouring boundaries.
      auto mean_relative = [&](std::int64_t from, std::int64_t to) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (std::int64_t f = from; f < to; ++f)
          if (work.Present(i, f) && work.Present(j, f)) sum += work.P(i, f) - work.P(j, f);
        return sum;
      };
      std::vector<std::int64_t> kept;
      for (std::size_t k = 0; k < boundaries.size(); ++k) {
        const std::int64_t at = boundaries[k].first;
        const std::int64_t before = std::max(k > 0 ? boundaries[k - 1].first : 0, at - 10);
        const std::int64_t after = std::min(k + 1 < boundaries.size() ? boundaries[k + 1].first : work.frames, at + 10);
        if (mean_relative(before, at).dot(mean_relative(at, after)) < 0) kept.push_back(at);
      }
      if (kept.empty()) continue;
      // Each stretch between kept boundaries is judged by its own orientation: it is exchanged
      // when it is short and points the pair the other way from the take's long stretches (which
      // a swap never is). Deciding by alternation instead (every other stretch) let one missed
      // boundary flip the labelling of every stretch after it (realistic seed 1: 3 takes of 210
      // kept lip swaps that way); judged on its own, a missed boundary leaves only its own stretch
      // too long to exchange. The orientation also keeps two found swap ends with both starts
      // missed (a closure too close to tell at the start) from making the correctly labelled
      // stretch between them look like a swap.
      std::vector<std::pair<std::int64_t, std::int64_t>> stretches;
      for (std::size_t k = 0; k <= kept.size(); ++k)
        stretches.emplace_back(k == 0 ? 0 : kept[k - 1], k < kept.size() ? kept[k] : work.frames);
      Eigen::Vector3d majority = Eigen::Vector3d::Zero();
      for (const auto& [first, end] : stretches)
        if (end - first > options.swap_max_frames) majority += mean_relative(first, end);
      if (majority.isZero()) majority = mean_relative(0, work.frames);  // every stretch short: the take's mean
      for (const auto& [first, end] : stretches) {
        if (mean_relative(first, end).dot(majority) >= 0) continue;  // pointing the take's way
        if (end - first > options.swap_max_frames || first == 0 || end == work.frames) {
          // too long to be sure, or open at the take's start or end
          ++summary.unpaired_swap_boundaries;
          continue;
        }
        summary.changed_samples += work.Exchange(i, j, first, end);
        double gain = 0;
        for (const auto& [at, g] : boundaries)
          if (at == first || at == end) gain = gain == 0 ? g : std::min(gain, g);
        summary.found.push_back({"swap", first, end - first, {i, j}, gain});
        ++summary.swaps;
        summary.swap_frames += end - first;
      }
    }
}

// 2b. Swaps into a gap: while one marker of a pair is occluded the tracker can give its label to
// the other for a few frames; marker i is then missing where marker j's column holds i's samples
// (realistic actor: a lower-lip marker hidden by the opening mouth took the upper lip's label; the
// gap fill then ran through those samples, 20–45 mm off for ~40 frames, in 5 of 210 takes of the
// seed-1 session). FindSwaps needs both markers on both sides of a boundary, so it cannot see
// these. A stretch where i is missing and j present is taken, extended either way through frames
// where both are present while j's sample continues i's trajectory better than i's own does (the
// swap went on after the partner reappeared), and exchanged back when i's own samples on both
// sides predict its ends within the swap margin and j's column, where its own samples border the
// stretch, jumps there by more than the margin.
void FindSwapsIntoGaps(Work& work, const MarkerArtefactOptions& options, MarkerArtefactSummary& summary) {
  const int markers = static_cast<int>(work.tracks.size());
  const auto extrapolate = [](const Eigen::Vector3d& near, const Eigen::Vector3d& far) { return Eigen::Vector3d(2 * near - far); };
  for (int j = 0; j < markers; ++j)
    for (int i = 0; i < markers; ++i) {
      if (i == j) continue;
      const double margin = std::max(options.swap_margin_k * work.Scale(i), options.swap_min_gain_mm);
      const auto both = [&](std::int64_t f) { return work.Present(i, f) && work.Present(j, f); };
      for (std::int64_t first = 1; first < work.frames; ++first) {
        if (!work.Present(j, first) || work.Present(i, first) || !work.Present(i, first - 1)) continue;
        std::int64_t end = first;
        while (end < work.frames && work.Present(j, end) && !work.Present(i, end)) ++end;
        const std::int64_t resume = end;
        // i's samples in the stretch [lo, hi) are j's column.
        std::int64_t lo = first, hi = end;
        while (lo >= 2 && both(lo - 1) && hi - lo < options.swap_max_frames) {
          const Eigen::Vector3d predicted = hi - lo > 1 ? extrapolate(work.P(j, lo), work.P(j, lo + 1)) : work.P(j, lo);
          if ((work.P(j, lo - 1) - predicted).norm() + margin >= (work.P(i, lo - 1) - predicted).norm()) break;
          --lo;
        }
        while (hi + 2 < work.frames && both(hi) && hi - lo < options.swap_max_frames) {
          const Eigen::Vector3d predicted = hi - lo > 1 ? extrapolate(work.P(j, hi - 1), work.P(j, hi - 2)) : work.P(j, hi - 1);
          if ((work.P(j, hi) - predicted).norm() + margin >= (work.P(i, hi) - predicted).norm()) break;
          ++hi;
        }
        first = std::max(first, resume);
        if (hi - lo > options.swap_max_frames || lo < 2 || hi + 2 > work.frames) continue;
        if (!work.Present(i, lo - 1) || !work.Present(i, lo - 2) || !work.Present(i, hi) || !work.Present(i, hi + 1)) continue;
        // i's own samples either side reach the stretch's ends …
        if ((work.P(j, lo) - extrapolate(work.P(i, lo - 1), work.P(i, lo - 2))).norm() > margin ||
            (work.P(j, hi - 1) - extrapolate(work.P(i, hi), work.P(i, hi + 1))).norm() > margin)
          continue;
        // … and j's own samples, where they border it, do not.
        if (work.Present(j, lo - 1) && work.Present(j, lo - 2) &&
            (work.P(j, lo) - extrapolate(work.P(j, lo - 1), work.P(j, lo - 2))).norm() <= margin)
          continue;
        if (work.Present(j, hi) && work.Present(j, hi + 1) &&
            (work.P(j, hi - 1) - extrapolate(work.P(j, hi), work.P(j, hi + 1))).norm() <= margin)
          continue;
        summary.changed_samples += work.Exchange(i, j, lo, hi);
        // How far j's label jumped: from j's last own sample before the stretch.
        std::int64_t before = lo - 1;
        while (before >= 0 && !work.Present(j, before)) --before;
        summary.found.push_back({"swap", lo, hi - lo, {i, j}, before >= 0 ? (work.P(i, lo) - work.P(j, before)).norm() : 0.0});
        ++summary.swaps;
        summary.swap_frames += hi - lo;
        first = std::max(first, hi);
      }
    }
}

// 3. Spikes. Every window that fits the rule is a candidate; the clearest are taken first, and a
// candidate next to a taken one is dropped, since its supports held spike samples (a spike's
// neighbours see half of it).
void FindSpikes(Work& work, const MarkerArtefactOptions& options, MarkerArtefactSummary& summary) {
  struct Candidate {
    std::int64_t first;
    int length;
    double score, largest;  // score: the smallest offset over its threshold in the window
  };
  std::vector<Eigen::Vector3d> prediction;
  for (int m = 0; m < static_cast<int>(work.tracks.size()); ++m) {
    const double scale = work.Scale(m);
    std::vector<Candidate> candidates;
    for (std::int64_t first = kSide; first + kSide < work.frames; ++first) {
      if (!work.Present(m, first)) continue;
      for (int length = 1; length <= options.spike_max_frames && first + length + kSide <= work.frames; ++length) {
        double support_rms = 0;
        if (!work.Predict(m, first, length, prediction, support_rms)) continue;
        if (support_rms > options.support_k * scale) continue;
        const WindowFit& fit = work.Fit(length);
        double score = 1e30, largest = 0;
        for (int t = 0; t < length; ++t) {
          if (!work.Present(m, first + t)) continue;
          const double off = (work.P(m, first + t) - prediction[static_cast<std::size_t>(t)]).norm();
          // Against the larger of the marker's scale and its neighbours' own misfit, so a window in
          // a burst of fast movement needs a larger offset than one in a still stretch.
          const double local = std::max(scale, support_rms);
          score = std::min(score, off / std::max(options.spike_k * local * fit.gain[static_cast<std::size_t>(t)], options.spike_min_mm));
          largest = std::max(largest, off);
        }
        if (score > 1) candidates.push_back({first, length, score, largest});
      }
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    std::vector<char> near_taken(static_cast<std::size_t>(work.frames), 0);
    for (const Candidate& c : candidates) {
      bool blocked = false;
      for (std::int64_t f = c.first - kSide; f < c.first + c.length + kSide && !blocked; ++f)
        blocked = f >= 0 && f < work.frames && near_taken[static_cast<std::size_t>(f)] == 2;
      if (blocked) continue;
      std::int64_t removed = 0;
      for (std::int64_t f = c.first; f < c.first + c.length; ++f) {
        near_taken[static_cast<std::size_t>(f)] = 2;
        if (!work.Present(m, f)) continue;
        work.tracks[static_cast<std::size_t>(m)].present[static_cast<std::size_t>(f)] = 0;
        work.take.SetMissing(f, m);
        ++removed;
      }
      summary.found.push_back({"spike", c.first, c.length, {m}, c.largest});
      ++summary.spikes;
      summary.spike_samples += removed;
      summary.changed_samples += removed;
    }
  }
}

}  // namespace

void MarkerArtefactOptions::Check() const {
  CheckOption(jump_max_frames >= 1 && jump_max_frames <= 30, kOwner, "jump_max_frames", jump_max_frames, "must be in [1, 30]");
  CheckOption(std::isfinite(jump_min_mm) && jump_min_mm > 0, kOwner, "jump_min_mm", jump_min_mm, "must be > 0");
  CheckOption(std::isfinite(jump_k) && jump_k > 0, kOwner, "jump_k", jump_k, "must be > 0");
  CheckOption(jump_min_share > 0 && jump_min_share <= 1, kOwner, "jump_min_share", jump_min_share, "must be in (0, 1]");
  CheckOption(swap_max_distance_mm > 0, kOwner, "swap_max_distance_mm", swap_max_distance_mm, "must be > 0");
  CheckOption(std::isfinite(swap_margin_k) && swap_margin_k > 0, kOwner, "swap_margin_k", swap_margin_k, "must be > 0");
  CheckOption(std::isfinite(swap_min_gain_mm) && swap_min_gain_mm > 0, kOwner, "swap_min_gain_mm", swap_min_gain_mm,
              "must be > 0");
  CheckOption(swap_max_frames >= 1, kOwner, "swap_max_frames", swap_max_frames, "must be >= 1");
  CheckOption(spike_max_frames >= 1 && spike_max_frames <= 30, kOwner, "spike_max_frames", spike_max_frames,
              "must be in [1, 30]");
  CheckOption(std::isfinite(spike_k) && spike_k > 0, kOwner, "spike_k", spike_k, "must be > 0");
  CheckOption(std::isfinite(spike_min_mm) && spike_min_mm >= 0, kOwner, "spike_min_mm", spike_min_mm, "must be >= 0");
  CheckOption(std::isfinite(support_k) && support_k > 0, kOwner, "support_k", support_k, "must be > 0");
}

MarkerArtefactSummary RepairMarkerArtefacts(core::Take& take, const MarkerArtefactOptions& options) {
  options.Check();
  MarkerArtefactSummary summary;
  if (!options.enabled || take.frame_count() < 2 * kSide + 1 || take.marker_count() == 0) return summary;
  Work work{take, {}, 0, {}, 0};
  work.Load();
  EstimateScales(work);
  summary.noise_scale_mm = work.take_scale;
  if (work.take_scale <= 0) return summary;  // too little data to know what is far
  if (options.repair_jumps) FindJumps(work, options, summary);
  if (options.repair_swaps) {
    FindSwaps(work, options, summary);
    FindSwapsIntoGaps(work, options, summary);
  }
  if (options.remove_spikes) FindSpikes(work, options, summary);
  return summary;
}

MarkerArtefactSummary RunMarkerArtefacts(PrepTake& take, const SessionContext& context,
                                         const MarkerArtefactOptions& options) {
  (void)context;
  const MarkerArtefactSummary summary = RepairMarkerArtefacts(take.lab, options);
  nlohmann::json found = nlohmann::json::array();
  for (const auto& a : summary.found) {
    nlohmann::json names = nlohmann::json::array();
    for (int m : a.markers) names.push_back(take.lab.marker_names[static_cast<std::size_t>(m)]);
    found.push_back({{"kind", a.kind}, {"first_frame", take.lab.first_frame + a.first_frame}, {"frames", a.frames},
                     {"markers", names}, {"magnitude_mm", a.magnitude_mm}});
  }
  take.AddHistory(core::Stage::kHeadFrame,
                  {{"step", "marker artefacts"}, {"enabled", options.enabled}, {"jumps", summary.jumps},
                   {"jump_frames", summary.jump_frames}, {"swaps", summary.swaps}, {"swap_frames", summary.swap_frames},
                   {"unpaired_swap_boundaries", summary.unpaired_swap_boundaries}, {"spikes", summary.spikes},
                   {"spike_samples", summary.spike_samples}, {"changed_samples", summary.changed_samples},
                   {"noise_scale_mm", summary.noise_scale_mm}, {"found", found}});
  return summary;
}

}  // namespace facecap::prep
