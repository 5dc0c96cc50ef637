#include "core/io/textgrid_tiers.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::io::labels {

std::string AppendInterval(core::LabelTier& tier, core::Interval interval) {
  if (!std::isfinite(interval.start_s) || !std::isfinite(interval.end_s)) return "has a time that is not a finite number";
  if (interval.end_s < interval.start_s)
    return fmt::format("ends at {}, before it starts at {}", FormatDouble(interval.end_s), FormatDouble(interval.start_s));
  if (!tier.intervals.empty()) {
    const double previous_end = tier.intervals.back().end_s;
    if (interval.start_s < previous_end) {
      if (previous_end - interval.start_s > kOverlapToleranceS || previous_end > interval.end_s)
        return fmt::format("starts at {}, before the previous interval ends at {} (intervals must be in time order "
                           "and must not overlap)",
                           FormatDouble(interval.start_s), FormatDouble(previous_end));
      interval.start_s = previous_end;
    }
  }
  tier.intervals.push_back(std::move(interval));
  return {};
}

std::string AppendPoint(core::LabelTier& tier, core::PointLabel point) {
  if (!std::isfinite(point.time_s)) return "has a time that is not a finite number";
  if (!tier.points.empty() && point.time_s < tier.points.back().time_s)
    return fmt::format("lies at {}, before the previous point at {} (points must be in time order)",
                       FormatDouble(point.time_s), FormatDouble(tier.points.back().time_s));
  tier.points.push_back(std::move(point));
  return {};
}

void FitDomains(core::Annotation& annotation) {
  for (std::size_t k = 0; k < annotation.tiers.size(); ++k) {
    core::LabelTier& tier = annotation.tiers[k];
    if (tier.kind == core::TierKind::kInterval && !tier.intervals.empty()) {
      tier.start_s = std::min(tier.start_s, tier.intervals.front().start_s);
      tier.end_s = std::max(tier.end_s, tier.intervals.back().end_s);
    } else if (tier.kind == core::TierKind::kPoint && !tier.points.empty()) {
      tier.start_s = std::min(tier.start_s, tier.points.front().time_s);
      tier.end_s = std::max(tier.end_s, tier.points.back().time_s);
    }
    tier.end_s = std::max(tier.end_s, tier.start_s);
    annotation.start_s = std::min(annotation.start_s, tier.start_s);
    annotation.end_s = std::max(annotation.end_s, tier.end_s);
  }
  annotation.end_s = std::max(annotation.end_s, annotation.start_s);
}

std::string DescribeTier(std::size_t index, const std::string& name) {
  return fmt::format("tier {} (\"{}\")", index + 1, name);
}

void CheckWritable(const core::Annotation& annotation) {
  if (!std::isfinite(annotation.start_s) || !std::isfinite(annotation.end_s))
    throw Error("the annotation's time domain is not finite; cannot write it");
  for (std::size_t k = 0; k < annotation.tiers.size(); ++k) {
    const core::LabelTier& tier = annotation.tiers[k];
    if (!std::isfinite(tier.start_s) || !std::isfinite(tier.end_s))
      throw Error(DescribeTier(k, tier.name) + " has a time domain that is not finite; cannot write it");
    // Re-running the reader's rules on a scratch tier gives writers the same notion of valid.
    core::LabelTier scratch;
    for (std::size_t i = 0; i < tier.intervals.size() && tier.kind == core::TierKind::kInterval; ++i)
      if (std::string problem = AppendInterval(scratch, tier.intervals[i]); !problem.empty())
        throw Error(fmt::format("interval {} of {} {}; cannot write it", i + 1, DescribeTier(k, tier.name), problem));
    for (std::size_t i = 0; i < tier.points.size() && tier.kind == core::TierKind::kPoint; ++i)
      if (std::string problem = AppendPoint(scratch, tier.points[i]); !problem.empty())
        throw Error(fmt::format("point {} of {} {}; cannot write it", i + 1, DescribeTier(k, tier.name), problem));
  }
}

core::Annotation CoverTiers(const core::Annotation& annotation) {
  CheckWritable(annotation);
  core::Annotation covered;
  covered.start_s = annotation.start_s;
  covered.end_s = annotation.end_s;
  covered.tiers.reserve(annotation.tiers.size());
  for (const core::LabelTier& tier : annotation.tiers) {
    core::LabelTier out;
    out.name = tier.name;
    out.kind = tier.kind;
    out.start_s = tier.start_s;
    out.end_s = tier.end_s;
    if (tier.kind == core::TierKind::kPoint) {
      out.points = tier.points;
    } else {
      out.intervals.reserve(tier.intervals.size() + 2);
      // Snapping within the tolerance (as AppendInterval does) keeps tiny writer overlaps valid.
      for (const core::Interval& interval : tier.intervals) {
        if (!out.intervals.empty() && interval.start_s > out.intervals.back().end_s)
          out.intervals.push_back({out.intervals.back().end_s, interval.start_s, ""});
        AppendInterval(out, interval);
      }
    }
    covered.tiers.push_back(std::move(out));
  }
  FitDomains(covered);
  // Only after fitting is the tier domain final, so the leading and trailing gaps come last.
  for (core::LabelTier& tier : covered.tiers) {
    if (tier.kind != core::TierKind::kInterval) continue;
    if (tier.intervals.empty()) {
      tier.intervals.push_back({tier.start_s, tier.end_s, ""});
      continue;
    }
    if (tier.intervals.front().start_s > tier.start_s)
      tier.intervals.insert(tier.intervals.begin(), core::Interval{tier.start_s, tier.intervals.front().start_s, ""});
    if (tier.intervals.back().end_s < tier.end_s) tier.intervals.push_back({tier.intervals.back().end_s, tier.end_s, ""});
  }
  return covered;
}

}  // namespace facecap::io::labels
