// The gap-fill stage: options, the walk over a take's gaps, the per-gap reports, and the head-frame
// bookkeeping of prep. The methods are gap_fill_methods.cpp and gap_fill_pca.cpp, the choice
// gap_fill_validate.cpp.
#include "prep/gap_fill.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/options.h"
#include "core/parallel.h"
#include "prep/gap_fill_internal.h"
#include "prep/gap_fill_validate.h"

namespace facecap::prep {

void GapFillOptions::Check() const {
  CheckOption(std::isfinite(pchip_max_gap_s) && pchip_max_gap_s >= 0, "gap_fill", "pchip_max_gap_s",
              pchip_max_gap_s, "must be >= 0");
  CheckOption(std::isfinite(max_gap_s) && max_gap_s >= 0, "gap_fill", "max_gap_s", max_gap_s, "must be >= 0");
  CheckOption(max_gap_s >= pchip_max_gap_s, "gap_fill", "max_gap_s", max_gap_s, "must be >= pchip_max_gap_s");
  CheckOption(method == Method::kAuto || method == Method::kPchip || method == Method::kPca ||
                  method == Method::kRigid || method == Method::kPattern,
              "gap_fill", "method", static_cast<int>(method), "must be auto, pchip, pca, rigid or pattern");
  CheckOption(pca_components >= 0, "gap_fill", "pca_components", pca_components, "must be >= 0 (0 = by variance)");
  CheckOption(pca_variance > 0 && pca_variance <= 1, "gap_fill", "pca_variance", pca_variance, "must be in (0, 1]");
  CheckOption(validation_gaps >= 1, "gap_fill", "validation_gaps", validation_gaps, "must be >= 1");
  CheckOption(std::isfinite(window_s) && window_s > 0, "gap_fill", "window_s", window_s, "must be > 0");
  CheckOption(min_training_frames >= 3, "gap_fill", "min_training_frames", min_training_frames, "must be >= 3");
  CheckOption(threads >= 0, "gap_fill", "threads", threads, "must be >= 0 (0 = every core)");
  for (const auto& name : markers) CheckOption(!name.empty(), "gap_fill", "markers", "\"\"", "must not name an empty marker");
  for (const auto& name : donors) CheckOption(!name.empty(), "gap_fill", "donors", "\"\"", "must not name an empty marker");
  if (method == Method::kRigid && !donors.empty()) {
    std::string names;
    for (const auto& name : donors) names += (names.empty() ? "" : ",") + name;
    CheckOption(donors.size() >= 3, "gap_fill", "donors", names, "must name at least 3 markers for the rigid method");
  }
}

const char* ToString(GapFillOptions::Method method) {
  using Method = GapFillOptions::Method;
  switch (method) {
    case Method::kAuto: return "auto";
    case Method::kPchip: return "pchip";
    case Method::kPca: return "pca";
    case Method::kRigid: return "rigid";
    case Method::kPattern: return "pattern";
  }
  return "?";
}

GapFillOptions::Method ParseGapFillMethod(const std::string& text, const std::string& option) {
  using Method = GapFillOptions::Method;
  for (Method method : {Method::kAuto, Method::kPchip, Method::kPca, Method::kRigid, Method::kPattern})
    if (text == ToString(method)) return method;
  throw OptionsError(option + " = " + text + " must be auto, pchip, pca, rigid or pattern");
}

nlohmann::json ToJson(const GapReport& r) {
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json json = {{"marker", r.marker},
                         {"first", r.first},
                         {"frames", r.frames},
                         {"seconds", r.seconds},
                         {"filled", r.filled},
                         {"method", r.filled ? nlohmann::json(r.method) : nlohmann::json(nullptr)},
                         {"validation_gaps", r.validation_gaps},
                         {"validation_frames", r.validation_frames},
                         {"validation_rmse_mm", number(r.validation_rmse_mm)},
                         {"pchip_validation_rmse_mm", number(r.pchip_validation_rmse_mm)}};
  if (!r.detail.empty()) json["detail"] = r.detail;
  if (!r.reason.empty()) json["reason"] = r.reason;
  return json;
}

namespace {

using gap_internal::Gap;
using gap_internal::Index;

Index FramesFor(double seconds, double rate_hz) {
  // A gap of n frames lasts n / rate; the epsilon keeps 0.1 s at 60 Hz at 6 frames.
  return static_cast<Index>(std::floor(seconds * rate_hz + 1e-6));
}

void MarkFilled(core::Take& take, Index f, int m, const Eigen::Vector3d& value) {
  take.Position(f, m) = value.cast<float>();
  take.flags(f, m) = static_cast<std::uint8_t>((take.flags(f, m) & ~core::kMeasured) | core::kFilled);
}

// The markers whose gaps are filled; throws OptionsError for a name the take lacks.
std::vector<int> SelectedMarkers(const core::Take& take, const GapFillOptions& options, const std::string& name) {
  std::vector<int> selected;
  if (options.markers.empty()) {
    for (int m = 0; m < take.marker_count(); ++m) selected.push_back(m);
    return selected;
  }
  for (const auto& marker : options.markers) {
    const int m = take.FindMarker(marker);
    if (m < 0)
      throw OptionsError("gap_fill.markers = " + marker + " is not a marker of " + name + " (it has " +
                         std::to_string(take.marker_count()) + " markers, e.g. " +
                         (take.marker_count() > 0 ? take.marker_names.front() : std::string("none")) + ")");
    if (std::find(selected.begin(), selected.end(), m) == selected.end()) selected.push_back(m);
  }
  std::sort(selected.begin(), selected.end());
  return selected;
}

// The chosen donors must be markers of the take (their indices are looked up per gap).
void CheckDonors(const core::Take& take, const GapFillOptions& options, const std::string& name) {
  for (const auto& donor : options.donors)
    if (take.FindMarker(donor) < 0)
      throw OptionsError("gap_fill.donors = " + donor + " is not a marker of " + name + " (it has " +
                         std::to_string(take.marker_count()) + " markers, e.g. " +
                         (take.marker_count() > 0 ? take.marker_names.front() : std::string("none")) + ")");
}

// Fills `work`'s gaps; `filled` receives every (frame, marker) written.
GapFillSummary FillGaps(core::Take& work, const GapFillOptions& options, const std::string& name,
                        std::vector<std::pair<Index, int>>& filled) {
  options.Check();
  const std::string where = name + ", gap fill: ";
  if (!(work.rate_hz > 0)) throw Error(where + "the take has no frame rate; set rate_hz before filling gaps");
  const std::vector<int> selected = SelectedMarkers(work, options, name);
  CheckDonors(work, options, name);
  GapFillSummary summary;
  const gap_internal::Data d = gap_internal::Load(work);
  const Index long_max = FramesFor(options.max_gap_s, work.rate_hz);
  for (Index f = 0; f < d.frames; ++f) {
    bool all = true;
    for (int m = 0; m < d.markers && all; ++m) all = d.Usable(f, m);
    summary.complete_frames += all ? 1 : 0;
  }

  // Every gap with something fillable in it, in marker then frame order.
  std::vector<Gap> gaps;
  for (int m : selected)
    for (Index f = 0; f < d.frames;) {
      if (d.Usable(f, m)) {
        ++f;
        continue;
      }
      Gap gap{m, f, 0};
      while (f < d.frames && !d.Usable(f, m)) ++f;
      gap.count = f - gap.first;
      bool fillable = false;
      for (Index g = gap.first; g < gap.end() && !fillable; ++g) fillable = d.Fillable(g, m);
      if (fillable) gaps.push_back(gap);
    }
  summary.gaps = static_cast<int>(gaps.size());
  std::vector<gap_internal::Choice> choices(gaps.size());
  std::vector<GapReport> reports(gaps.size());
  const int threads = options.threads == 0 ? core::HardwareThreads() : options.threads;
  core::ParallelFor(gaps.size(), threads, [&](std::size_t i) {
    const Gap& gap = gaps[i];
    GapReport& report = reports[i];
    report.marker = work.marker_names[static_cast<std::size_t>(gap.marker)];
    report.first = gap.first;
    report.frames = gap.count;
    report.seconds = static_cast<double>(gap.count) / work.rate_hz;
    if (gap.first == 0 || gap.end() == d.frames) {
      report.reason = gap.first == 0 ? "at the take's start (no sample before it)" : "at the take's end (no sample after it)";
      return;
    }
    if (gap.count > long_max) {
      report.reason = "longer than max_gap_s (" + std::to_string(options.max_gap_s) + " s)";
      return;
    }
    choices[i] = gap_internal::ChooseAndFill(d, gap, work.rate_hz, options, work.marker_names);
    const auto& c = choices[i];
    report.filled = c.filled;
    report.method = c.method;
    report.detail = c.detail;
    report.reason = c.reason;
    report.validation_gaps = c.validation_gaps;
    report.validation_frames = c.validation_frames;
    report.validation_rmse_mm = c.validation_rmse;
    report.pchip_validation_rmse_mm = c.pchip_rmse;
  });

  for (std::size_t i = 0; i < gaps.size(); ++i) {
    const Gap& gap = gaps[i];
    const gap_internal::Choice& c = choices[i];
    std::int64_t samples = 0;
    for (Index k = 0; k < gap.count; ++k) samples += d.Fillable(gap.first + k, gap.marker) ? 1 : 0;
    if (!c.filled) {
      summary.left_missing += samples;
      continue;
    }
    for (Index k = 0; k < gap.count; ++k) {
      const Index f = gap.first + k;
      if (!d.Fillable(f, gap.marker)) continue;
      MarkFilled(work, f, gap.marker, c.values.row(k).transpose());
      filled.emplace_back(f, gap.marker);
    }
    ++summary.gaps_filled;
    summary.filled_samples += samples;
    if (c.method == "pchip") summary.filled_by_pchip += samples;
    if (c.method == "pca") summary.filled_by_pca += samples;
    if (c.method == "rigid") summary.filled_by_rigid += samples;
    if (c.method == "pattern") summary.filled_by_pattern += samples;
    summary.correlation_fallbacks += c.fallback ? 1 : 0;
    summary.pca_components = std::max(summary.pca_components, c.components);
  }
  summary.filled_by_correlation = summary.filled_by_pca + summary.filled_by_rigid + summary.filled_by_pattern;
  const std::int64_t fillable = summary.filled_samples + summary.left_missing;
  summary.filled_fraction = fillable > 0 ? static_cast<double>(summary.filled_samples) / static_cast<double>(fillable) : 1.0;
  summary.reports = std::move(reports);
  return summary;
}

bool PoseValid(const PrepTake& take, Index f) {
  return take.head_pose.rows() > f && take.head_pose.cols() == 12 && take.head_pose.row(f).allFinite();
}

}  // namespace

GapFillSummary FillTakeGaps(core::Take& take, const GapFillOptions& options, const std::string& name) {
  std::vector<std::pair<Index, int>> filled;
  return FillGaps(take, options, name, filled);
}

GapFillSummary RunGapFill(PrepTake& take, const SessionContext& context, const GapFillOptions& options) {
  (void)context;  // the fill needs nothing session-wide: correlations are learnt per take
  options.Check();
  core::Take& work = take.head ? *take.head : take.lab;
  const std::string name = "take " + take.id;
  if (take.head && (take.head->frame_count() != take.lab.frame_count() ||
                    take.head->marker_count() != take.lab.marker_count()))
    throw Error(name + ", gap fill: the head-frame markers do not match the lab markers in shape; rerun the head frame stage");
  std::vector<std::pair<Index, int>> filled;
  GapFillSummary summary = FillGaps(work, options, name, filled);
  summary.head_frame = take.head.has_value();
  if (take.head)
    for (const auto& [f, m] : filled) {
      if (!PoseValid(take, f) || take.lab.IsPresent(f, m) || (take.lab.flags(f, m) & core::kInvalid)) continue;
      const auto pose = take.head_pose.row(f);
      Eigen::Matrix3d lab_from_head_r;
      lab_from_head_r << pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), pose(6), pose(7), pose(8);
      const Eigen::Vector3d t(pose(9), pose(10), pose(11));
      MarkFilled(take.lab, f, m, lab_from_head_r * work.Position(f, m).cast<double>() + t);
      ++summary.lab_filled_samples;
    }

  take.AddHistory(core::Stage::kGaps, {{"frame", summary.head_frame ? "head" : "lab"},
                                       {"method", ToString(options.method)},
                                       {"gaps", summary.gaps},
                                       {"gaps_filled", summary.gaps_filled},
                                       {"filled_samples", summary.filled_samples},
                                       {"filled_by_pchip", summary.filled_by_pchip},
                                       {"filled_by_pca", summary.filled_by_pca},
                                       {"filled_by_rigid", summary.filled_by_rigid},
                                       {"filled_by_pattern", summary.filled_by_pattern},
                                       {"correlation_fallbacks", summary.correlation_fallbacks},
                                       {"left_missing", summary.left_missing},
                                       {"pca_components", summary.pca_components},
                                       {"pchip_max_gap_s", options.pchip_max_gap_s},
                                       {"max_gap_s", options.max_gap_s},
                                       {"pca_variance", options.pca_variance},
                                       {"donors", options.donors}});
  return summary;
}

}  // namespace facecap::prep
