#include "prep/fap_stage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "core/options.h"

namespace facecap::prep {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void Fail(const PrepTake& take, const std::string& what) {
  throw Error("take " + take.id + ", faps: " + what);
}

bool SameFapu(const core::Fapu& a, const core::Fapu& b) {
  return a.irisd0 == b.irisd0 && a.es0 == b.es0 && a.ens0 == b.ens0 && a.mns0 == b.mns0 && a.mw0 == b.mw0;
}

double MedianOf(std::vector<double>& values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  const double upper = *middle;
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), middle));
}

}  // namespace

void FapOptions::Check() const {
  CheckOption(std::isfinite(neutral_window_s) && neutral_window_s > 0, "faps", "neutral_window_s", neutral_window_s,
              "must be finite and > 0 (s)");
}

FapSummary RunFaps(PrepTake& take, const SessionContext& context, const FapOptions& options) {
  options.Check();
  if (!context.face_layout || !context.fap_map)
    Fail(take, "the marker layout '" + context.layout.name +
                   "' is not a face layout (needs MPEG-4 facial markers and a FAP map); skipped");
  if (!take.head) Fail(take, "no head-frame markers; run the head frame stage first");
  const core::Take& head = *take.head;
  const std::int64_t frames = head.frame_count();
  if (frames != take.lab.frame_count())
    Fail(take, "the head-frame markers have " + std::to_string(frames) + " frames but the take has " +
                   std::to_string(take.lab.frame_count()) + "; rerun the head frame stage");

  FapSummary summary;
  summary.frames = frames;
  summary.fapu_measured = context.fapu.has_value();
  summary.fapu = context.fapu ? *context.fapu : core::EstimateFapu(context.layout);
  summary.neutral_from_first_frames = options.neutral_from_first_frames;

  // The session's map carries M, F0 and the layout neutral; rebuild it only when its FAPU are not
  // the ones chosen here (the pseudo-inverse it precomputes is not needed for F, but it is cheap).
  core::FapMap map = *context.fap_map;
  if (!SameFapu(map.fapu(), summary.fapu))
    map = core::FapMap(map.marker_names(), map.m(), map.x0(), map.f0(), summary.fapu, context.layout.name);

  // X: frames × 3n in the map's marker order; missing, invalid or absent markers are NaN so that
  // exactly the FAPs whose rows use them become NaN.
  const int n = map.marker_count();
  Eigen::MatrixXd x(frames, 3 * n);
  x.setConstant(kNaN);
  for (int k = 0; k < n; ++k) {
    const int column = head.FindMarker(map.marker_names()[static_cast<std::size_t>(k)]);
    if (column < 0) continue;
    for (std::int64_t f = 0; f < frames; ++f) {
      if (!head.IsPresent(f, column) || (head.flags(f, column) & core::kInvalid)) continue;
      x.block<1, 3>(f, 3 * k) = head.Position(f, column).cast<double>().transpose();
    }
  }

  if (options.neutral_from_first_frames) {
    const std::int64_t window = std::clamp<std::int64_t>(
        static_cast<std::int64_t>(std::llround(options.neutral_window_s * head.rate_hz)), 1, std::max<std::int64_t>(frames, 1));
    summary.neutral_frames = std::min(window, frames);
    Eigen::VectorXd x0 = map.x0();  // layout neutral where the window has no valid sample
    std::vector<double> values;
    values.reserve(static_cast<std::size_t>(summary.neutral_frames));
    for (int k = 0; k < n; ++k) {
      bool from_layout = false;
      for (int axis = 0; axis < 3; ++axis) {
        values.clear();
        for (std::int64_t f = 0; f < summary.neutral_frames; ++f)
          if (std::isfinite(x(f, 3 * k + axis))) values.push_back(x(f, 3 * k + axis));
        if (values.empty()) {
          from_layout = true;
          continue;
        }
        x0[3 * k + axis] = MedianOf(values);
      }
      if (from_layout) ++summary.neutral_markers_from_layout;
    }
    map.set_x0(x0);
  }

  take.faps = map.ToFapFrames(x);
  for (std::int64_t f = 0; f < frames; ++f) {
    const auto missing = static_cast<std::int64_t>(take.faps.row(f).array().isNaN().count());
    summary.missing_values += missing;
    if (missing == 0) ++summary.complete_frames;
  }

  take.AddHistory(core::Stage::kFaps, {{"fapu", {{"irisd0_mm", summary.fapu.irisd0},
                                     {"es0_mm", summary.fapu.es0},
                                     {"ens0_mm", summary.fapu.ens0},
                                     {"mns0_mm", summary.fapu.mns0},
                                     {"mw0_mm", summary.fapu.mw0}}},
                           {"fapu_source", summary.fapu_measured ? "measured" : "estimated from the layout"},
                           {"neutral", options.neutral_from_first_frames ? "first frames" : "layout"},
                           {"neutral_window_s", options.neutral_window_s},
                           {"neutral_frames", summary.neutral_frames},
                           {"neutral_markers_from_layout", summary.neutral_markers_from_layout},
                           {"frames", summary.frames},
                           {"complete_frames", summary.complete_frames},
                           {"missing_values", summary.missing_values}});
  return summary;
}

}  // namespace facecap::prep
