#include "prep/head_frame.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "core/error.h"
#include "core/options.h"
#include "prep/head_frame_fit.h"
#include "prep/head_frame_session_gains.h"
#include "prep/head_frame_slide_model.h"
#include "prep/head_frame_slide.h"

namespace facecap::prep {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
// Up to this many references the per-subset collinearity verdict is cached (2^n entries).
constexpr int kMaxCachedReferences = 16;
// Gauss-Newton iterations of the slide model: the pose and gains settle in 3–4; the drivers'
// displacement, re-read each time, contracts by about the gain per iteration.
constexpr int kSlideModelIterations = 8;

[[noreturn]] void Fail(const PrepTake& take, const std::string& what) {
  throw Error("take " + take.id + ", head frame: " + what);
}

// The reference markers as the fit sees them: neutral positions and where each sits in the take.
struct ReferenceSet {
  std::vector<std::string> names;
  std::vector<int> take_index;          // column in take.lab, -1 when the take lacks the marker
  std::vector<Eigen::Vector3d> neutral; // head frame, mm
  Eigen::MatrixXd neutral_distance;     // n × n
};

ReferenceSet CollectReferences(const PrepTake& take, const core::MarkerLayout& layout) {
  ReferenceSet refs;
  for (int m : layout.IndicesWithRole(core::MarkerRole::kReference)) {
    const auto& marker = layout.markers[static_cast<std::size_t>(m)];
    if (!marker.neutral_mm) continue;  // a reference without a neutral position cannot be fitted
    refs.names.push_back(marker.name);
    refs.take_index.push_back(take.lab.FindMarker(marker.name));
    refs.neutral.push_back(*marker.neutral_mm);
  }
  const int n = static_cast<int>(refs.names.size());
  if (n < 3)
    Fail(take, "the layout '" + layout.name + "' has only " + std::to_string(n) +
                   " reference markers (role \"reference\" with neutral_mm), at least 3 are needed");
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
  if (!detail::NonCollinear(refs.neutral, all))
    Fail(take, "the layout's reference markers are collinear; a head frame needs 3 not on one line");
  refs.neutral_distance.resize(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      refs.neutral_distance(i, j) = (refs.neutral[static_cast<std::size_t>(i)] - refs.neutral[static_cast<std::size_t>(j)]).norm();
  return refs;
}

// Bone tolerance: drops, one at a time, the reference in the most pairs whose distance left the
// tolerance, until all remaining pairs agree. `active` holds reference indices (in/out).
// Returns how many were dropped.
int RejectByBoneTolerance(const ReferenceSet& refs, const std::vector<Eigen::Vector3d>& lab, std::vector<int>& active,
                          double tolerance_mm) {
  return detail::DropDisagreeing(active, 1, tolerance_mm, [&](int i, int j) {
    return (lab[static_cast<std::size_t>(i)] - lab[static_cast<std::size_t>(j)]).norm() - refs.neutral_distance(i, j);
  });
}

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  double upper = *middle;
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), middle));
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(position));
  const std::size_t high = std::min(values.size() - 1, low + 1);
  return values[low] + (position - static_cast<double>(low)) * (values[high] - values[low]);
}

// {"ForeheadLeft": 120, …}: reference samples left out of slide refits, per reference.
nlohmann::json SlideDroppedJson(const HeadFrameSummary& summary) {
  nlohmann::json dropped = nlohmann::json::object();
  for (std::size_t i = 0; i < summary.slide_dropped_samples.size(); ++i)
    dropped[summary.reference_names[i]] = summary.slide_dropped_samples[i];
  return dropped;
}

// {"ForeheadLeft": {"drivers": […], "gain": [[…], …], "slide_rms_mm": 1.2}, …}: what the slide model learned.
nlohmann::json SlideModelJson(const HeadFrameSummary& summary) {
  nlohmann::json fit = nlohmann::json::object();
  for (std::size_t i = 0; i < summary.slide_model_gains.size(); ++i) {
    nlohmann::json gain = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      nlohmann::json row = nlohmann::json::array();
      for (int c = 0; c < 3; ++c) row.push_back(summary.slide_model_gains[i](r, c));
      gain.push_back(std::move(row));
    }
    fit[summary.reference_names[i]] = {{"drivers", summary.slide_model_drivers[i]},
                                       {"gain", std::move(gain)},
                                       {"slide_rms_mm", summary.slide_model_rms_mm[i]}};
  }
  return fit;
}

// {"BrowOuterLeft": {"mm_per_mm": 0.9, "left_out_samples": 140}, …}: anchors that moved with the brows.
nlohmann::json CoupledAnchorsJson(const HeadFrameSummary& summary) {
  nlohmann::json anchors = nlohmann::json::object();
  for (const auto& a : summary.slide_model_coupled_anchors)
    anchors[a.name] = {{"mm_per_mm", a.mm_per_mm}, {"left_out_samples", a.left_out}};
  return anchors;
}

}  // namespace

void HeadFrameOptions::Check() const {
  CheckOption(std::isfinite(bone_tolerance_mm) && bone_tolerance_mm > 0, "head_frame", "bone_tolerance_mm",
              bone_tolerance_mm, "must be finite and > 0");
  CheckOption(min_references >= 3, "head_frame", "min_references", min_references,
              "must be >= 3 (a rigid fit needs three non-collinear points)");
  CheckOption(std::isfinite(slide_window_s) && slide_window_s >= 0 && slide_window_s <= 2, "head_frame",
              "slide_window_s", slide_window_s, "must be in [0, 2] (a half-width in seconds)");
  CheckOption(std::isfinite(slide_smoothing_s) && slide_smoothing_s >= 0 && slide_smoothing_s <= 2, "head_frame",
              "slide_smoothing_s", slide_smoothing_s, "must be in [0, 2] (a half-width in seconds)");
  CheckOption(std::isfinite(slide_threshold) && slide_threshold > 0, "head_frame", "slide_threshold", slide_threshold,
              "must be finite and > 0 (a multiple of the smoothed pair-distance noise)");
  CheckOption(std::isfinite(anchor_max_spread_mm) && anchor_max_spread_mm >= 0, "head_frame", "anchor_max_spread_mm",
              anchor_max_spread_mm, "must be finite and >= 0 (0 uses no anchors)");
  CheckOption(slide_model_drivers >= 1 && slide_model_drivers <= 10, "head_frame", "slide_model_drivers",
              slide_model_drivers, "must be in [1, 10] (facial markers nearest to a reference)");
  CheckOption(std::isfinite(slide_model_driver_max_mm) && slide_model_driver_max_mm > 0, "head_frame",
              "slide_model_driver_max_mm", slide_model_driver_max_mm, "must be finite and > 0");
}

Eigen::Vector3d HeadAnglesFromRotation(const Eigen::Matrix3d& r) {
  // R = Ry(a)·Rx(q)·Rz(c) with q = −pitch has R(1,2) = −sin q, R(0,2)/R(2,2) = tan a, R(1,0)/R(1,1) = tan c.
  const double q = std::asin(std::clamp(-r(1, 2), -1.0, 1.0));
  const double yaw = std::atan2(r(0, 2), r(2, 2));
  const double roll = std::atan2(r(1, 0), r(1, 1));
  return Eigen::Vector3d(yaw, -q, roll);
}

Eigen::Matrix3d RotationFromHeadAngles(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, -Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

HeadFrameSummary RunHeadFrame(PrepTake& take, const SessionContext& context, const HeadFrameOptions& options) {
  return RunHeadFrame(take, context, options, nullptr);
}

HeadFrameSummary RunHeadFrame(PrepTake& take, const SessionContext& context, const HeadFrameOptions& options,
                              const HeadFrameSessionModel* session_model) {
  options.Check();
  if (!take.lab.point_unit.empty() && take.lab.point_unit != "mm")
    Fail(take, "marker positions are in '" + take.lab.point_unit + "', expected mm; convert the take first");
  const ReferenceSet refs = CollectReferences(take, context.layout);
  const int n = static_cast<int>(refs.names.size());
  const core::Take& lab = take.lab;
  const std::int64_t frames = lab.frame_count();
  const int markers = lab.marker_count();

  HeadFrameSummary summary;
  summary.frames = frames;
  summary.reference_markers = n;
  summary.reference_names = refs.names;

  core::Take head = lab;  // names, rates, flags, residuals, analog and metadata carry over unchanged
  take.head_pose.setConstant(frames, 12, kNaN);
  take.head_angles.setConstant(frames, 3, kNaN);
  take.head_residual_mm.assign(static_cast<std::size_t>(frames), kNaN);

  std::vector<signed char> collinear_cache(n <= kMaxCachedReferences ? (std::size_t{1} << n) : 0, -1);
  std::vector<Eigen::Vector3d> lab_ref(static_cast<std::size_t>(n));
  std::vector<int> active, candidates;
  active.reserve(static_cast<std::size_t>(n));
  candidates.reserve(static_cast<std::size_t>(n));
  std::vector<double> residuals;
  residuals.reserve(static_cast<std::size_t>(frames));
  std::vector<std::int64_t> valid_frames;
  valid_frames.reserve(static_cast<std::size_t>(frames));
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> accepted =
      Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(frames, n, false);

  // head = head_from_lab · lab with this frame's pose; NaN (missing) samples stay NaN through the
  // transform, so no per-marker branch is needed.
  const auto MapFrame = [&](std::int64_t f) {
    Eigen::Matrix3f head_from_lab;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) head_from_lab(c, r) = static_cast<float>(take.head_pose(f, 3 * r + c));
    const Eigen::Vector3f lab_origin = take.head_pose.block<1, 3>(f, 9).transpose().cast<float>();
    for (int m = 0; m < markers; ++m) head.Position(f, m) = head_from_lab * (lab.Position(f, m) - lab_origin);
  };

  for (std::int64_t f = 0; f < frames; ++f) {
    active.clear();
    for (int i = 0; i < n; ++i) {
      const int column = refs.take_index[static_cast<std::size_t>(i)];
      if (column < 0 || !lab.IsPresent(f, column) || (lab.flags(f, column) & core::kInvalid)) continue;
      const Eigen::Vector3d p = lab.Position(f, column).cast<double>();
      if (!p.allFinite()) continue;
      lab_ref[static_cast<std::size_t>(i)] = p;
      active.push_back(i);
    }
    candidates = active;
    const int dropped = RejectByBoneTolerance(refs, lab_ref, active, options.bone_tolerance_mm);
    summary.rejected_reference_samples += dropped;
    if (dropped > 0)  // flag exactly the dropped ones: candidates no longer in `active`
      for (int i : candidates)
        if (std::find(active.begin(), active.end(), i) == active.end())
          head.flags(f, refs.take_index[static_cast<std::size_t>(i)]) |= core::kInvalid;

    bool valid = static_cast<int>(active.size()) >= options.min_references;
    if (valid) {
      if (n <= kMaxCachedReferences) {
        unsigned mask = 0;
        for (int i : active) mask |= 1u << i;
        signed char& verdict = collinear_cache[mask];
        if (verdict < 0) verdict = detail::NonCollinear(refs.neutral, active) ? 1 : 0;
        valid = verdict == 1;
      } else {
        valid = detail::NonCollinear(refs.neutral, active);
      }
    }
    if (!valid) {
      ++summary.invalid_frames;
      head.positions.row(f).setConstant(std::numeric_limits<float>::quiet_NaN());
      for (int m = 0; m < markers; ++m) head.flags(f, m) |= core::kInvalid;
      continue;
    }

    for (int i : active) accepted(f, i) = true;
    const detail::RigidFit fit = detail::FitRigid(refs.neutral, lab_ref, active);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) take.head_pose(f, 3 * r + c) = fit.rotation(r, c);
    take.head_pose.block<1, 3>(f, 9) = fit.translation.transpose();
    take.head_residual_mm[static_cast<std::size_t>(f)] = fit.rms_mm;
    MapFrame(f);
    valid_frames.push_back(f);
  }

  if (options.slide_handling && !valid_frames.empty()) {
    detail::SlideInput input{&lab, &context.layout, refs.take_index, refs.neutral, std::move(accepted),
                             &take.head_pose, &take.head_residual_mm, session_model};
    const detail::SlideReport slide = detail::HandleSlidingReferences(
        input, {options.slide_window_s, options.slide_threshold, options.slide_smoothing_s, options.anchor_max_spread_mm,
                options.min_references});
    for (std::int64_t f : slide.changed) MapFrame(f);
    summary.pair_noise_mm = slide.pair_noise_mm;
    summary.slide_threshold_mm = slide.threshold_mm;
    summary.sliding_frames = slide.sliding_frames;
    summary.slide_refitted_frames = slide.refitted_frames;
    summary.slide_dropped_samples = slide.dropped_samples;
    summary.anchors = slide.anchors;
    summary.session_anchors = slide.session_anchors;
    summary.quiet_frames = slide.quiet;
    // A take whose references slid in a few frames only (a noise excursion) keeps the refits: the
    // model needs the brows to move to learn what they do to the skin.
    if (options.slide_model && 20 * slide.sliding_frames >= static_cast<std::int64_t>(valid_frames.size())) {
      detail::SlideModelInput model_input{&lab, &context.layout, refs.take_index, refs.neutral, &input.accepted,
                                          slide.anchors, slide.pair_noise_mm / std::sqrt(2.0), &take.head_pose,
                                          &take.head_residual_mm, {}};
      if (session_model && !session_model->slide_gains.empty()) {
        for (const std::string& name : refs.names) {
          const auto found = session_model->slide_gains.find(name);
          model_input.given_gains.push_back(found != session_model->slide_gains.end() ? found->second
                                                                                     : detail::SlideGain::Zero());
        }
        summary.slide_model_session_gains = true;
      }
      const detail::SlideModelReport model = detail::FitSlideModel(
          model_input, {options.slide_model_drivers, options.slide_model_driver_max_mm, kSlideModelIterations});
      if (model.fitted) {
        for (std::int64_t f : valid_frames) MapFrame(f);
        summary.slide_model_frames = model.frames;
        summary.slide_model_drivers = model.drivers;
        summary.slide_model_gains = model.gains;
        summary.slide_model_rms_mm = model.slide_rms_mm;
        summary.slide_model_coupled_anchors = model.coupled_anchors;
        for (const auto& information : model.gain_information) summary.slide_model_information.emplace_back(information);
      }
    }
  }
  for (std::int64_t f : valid_frames) residuals.push_back(take.head_residual_mm[static_cast<std::size_t>(f)]);

  if (valid_frames.empty())
    Fail(take, "no frame has " + std::to_string(options.min_references) +
                   " reference markers that agree with the layout within the bone tolerance (" +
                   std::to_string(options.bone_tolerance_mm) + " mm); check the reference labels and the layout");

  // Median pose: element-wise median of the valid rotations, projected back onto SO(3) — robust to
  // the odd wild frame, and for the small spread of a seated speaker close to the Karcher mean.
  Eigen::Matrix3d median = Eigen::Matrix3d::Zero();
  std::vector<double> column(valid_frames.size());
  for (int k = 0; k < 12; ++k) {
    for (std::size_t v = 0; v < valid_frames.size(); ++v) column[v] = take.head_pose(valid_frames[v], k);
    const double value = Median(column);
    if (k < 9) median(k / 3, k % 3) = value;
    else summary.median_translation[k - 9] = value;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(median, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) correction(2, 2) = -1.0;
  summary.median_rotation = svd.matrixU() * correction * svd.matrixV().transpose();

  const Eigen::Matrix3d median_inverse = summary.median_rotation.transpose();
  for (std::int64_t f : valid_frames) {
    Eigen::Matrix3d rotation;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation(r, c) = take.head_pose(f, 3 * r + c);
    const Eigen::Matrix3d relative = median_inverse * rotation;
    take.head_angles.row(f) = HeadAnglesFromRotation(relative).transpose();
    summary.max_rotation_deg = std::max(summary.max_rotation_deg, Eigen::AngleAxisd(relative).angle() * kRadToDeg);
  }

  summary.median_residual_mm = Median(residuals);
  summary.p95_residual_mm = Quantile(residuals, 0.95);
  summary.max_residual_mm = *std::max_element(residuals.begin(), residuals.end());
  take.head = std::move(head);

  take.AddHistory(core::Stage::kHeadFrame, {{"references", refs.names},
                                 {"bone_tolerance_mm", options.bone_tolerance_mm},
                                 {"min_references", options.min_references},
                                 {"frames", summary.frames},
                                 {"invalid_frames", summary.invalid_frames},
                                 {"rejected_reference_samples", summary.rejected_reference_samples},
                                 {"median_residual_mm", summary.median_residual_mm},
                                 {"p95_residual_mm", summary.p95_residual_mm},
                                 {"max_rotation_deg", summary.max_rotation_deg},
                                 {"slide_handling", options.slide_handling},
                                 {"slide_window_s", options.slide_window_s},
                                 {"slide_threshold", options.slide_threshold},
                                 {"slide_smoothing_s", options.slide_smoothing_s},
                                 {"anchor_max_spread_mm", options.anchor_max_spread_mm},
                                 {"pair_noise_mm", summary.pair_noise_mm},
                                 {"slide_threshold_mm", summary.slide_threshold_mm},
                                 {"sliding_frames", summary.sliding_frames},
                                 {"slide_refitted_frames", summary.slide_refitted_frames},
                                 {"slide_dropped_samples", SlideDroppedJson(summary)},
                                 {"anchors", summary.anchors},
                                 {"session_anchors", summary.session_anchors},
                                 {"slide_model", options.slide_model},
                                 {"slide_model_drivers", options.slide_model_drivers},
                                 {"slide_model_driver_max_mm", options.slide_model_driver_max_mm},
                                 {"slide_model_frames", summary.slide_model_frames},
                                 {"slide_model_session_gains", summary.slide_model_session_gains},
                                 {"slide_model_fit", SlideModelJson(summary)},
                                 {"slide_model_coupled_anchors", CoupledAnchorsJson(summary)},
                                 {kSlideModelTakeFitKey, SlideGainRecord(summary)},
                                 {"angles", "yaw/pitch/roll relative to the take's median pose"}});
  return summary;
}

}  // namespace facecap::prep
