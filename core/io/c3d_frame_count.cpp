#include "core/io/c3d_frame_count.h"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "core/io/c3d_internal.h"

namespace facecap::io::c3d {
namespace {

// The end of the 512-byte block that holds byte `end` − 1: where a file written to the standard ends.
std::uint64_t PaddedEnd(std::uint64_t end) { return (end + 511) / 512 * 512; }

struct Claim {
  std::uint64_t count;
  std::string source;
  std::uint64_t at;
};

std::string Describe(const std::vector<Claim>& claims) {
  std::string text;
  for (std::size_t i = 0; i < claims.size(); ++i)
    text += fmt::format("{}{} say{} {}", i == 0 ? "" : ", ", claims[i].source,
                        claims[i].source.starts_with("header") ? "" : "s", claims[i].count);
  return text;
}

}  // namespace

FrameDecision DecideFrameCount(const FrameEvidence& e) {
  constexpr std::uint64_t kSaturated = kMaxCount;  // 65535: a 16-bit word at its limit
  FrameDecision decision;
  std::vector<Claim> exact;
  std::uint64_t bound = 0;
  std::string bound_source;
  std::uint64_t bound_at = 0;
  const bool header_ordered = e.header_last >= e.header_first;
  if (header_ordered && e.header_last != kSaturated) {
    exact.push_back({e.header_last - e.header_first + 1, "header words 4 and 5", 6});
  } else if (header_ordered) {
    bound = e.header_last - e.header_first + 1;
    bound_source = fmt::format("header word 5 (last frame) at its 16-bit limit {}", kSaturated);
    bound_at = 8;
  }
  const bool trial_valid = e.trial_start && e.trial_end && *e.trial_start >= 1 && *e.trial_end >= *e.trial_start;
  if (trial_valid)
    exact.push_back({*e.trial_end - *e.trial_start + 1, "TRIAL:ACTUAL_START_FIELD and TRIAL:ACTUAL_END_FIELD", e.trial_at});
  if (e.long_frames && *e.long_frames >= 1) exact.push_back({*e.long_frames, "POINT:LONG_FRAMES", e.long_frames_at});
  if (e.point_frames && *e.point_frames == kSaturated) {
    if (kSaturated > bound) {
      bound = kSaturated;
      bound_source = fmt::format("POINT:FRAMES at its 16-bit limit {}", kSaturated);
      bound_at = e.point_frames_at;
    }
  } else if (e.point_frames) {
    exact.push_back({*e.point_frames, "POINT:FRAMES", e.point_frames_at});
  }

  // What the data hold: `strict` without the last block's zero padding, `loose` with it.
  const bool no_data = e.frame_bytes == 0;
  const std::uint64_t unlimited = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t loose = no_data ? unlimited : e.whole_frames;
  const std::uint64_t strict = no_data ? unlimited : e.whole_frames - std::min(e.padding_frames, e.whole_frames);
  std::vector<Claim> candidates, ignored;
  for (const Claim& claim : exact) (claim.count >= bound ? candidates : ignored).push_back(claim);
  auto largest_within = [&](std::uint64_t limit) -> const Claim* {
    const Claim* best = nullptr;
    for (const Claim& claim : candidates)
      if (claim.count <= limit && (best == nullptr || claim.count > best->count)) best = &claim;
    return best;
  };
  const Claim* chosen = largest_within(strict);
  if (chosen == nullptr) chosen = largest_within(loose);
  // Frames that hold no data: no byte backs any count, so the smallest is the least believed; the
  // reader refuses a count above kMaxFramesWithoutData.
  if (no_data && !candidates.empty())
    chosen = &*std::min_element(candidates.begin(), candidates.end(),
                                [](const Claim& a, const Claim& b) { return a.count < b.count; });
  const std::string data_source = "the data's length";
  if (chosen != nullptr) {
    decision.count = chosen->count;
    decision.source = chosen->source;
    decision.at = chosen->at;
  } else if (!candidates.empty() || bound > 0) {
    if (candidates.empty() && strict >= bound) {
      // Only "at least": the data decide (POINT:FRAMES = 65535 with no TRIAL group).
      decision.count = no_data ? bound : strict;
      decision.source = no_data ? bound_source : data_source;
      decision.at = no_data ? bound_at : e.data_start;
      if (!no_data)
        decision.warnings.push_back(fmt::format("only a lower bound on the frame count ({}: at least {}{}); the "
                                                "data's length gives {} frames, which were read",
                                                bound_source, bound,
                                                ignored.empty() ? "" : "; " + Describe(ignored) + ", below it, ignored",
                                                strict));
    } else if (candidates.empty() && loose >= bound) {
      decision.count = bound;
      decision.source = bound_source;
      decision.at = bound_at;
    } else {
      decision.count = loose;
      decision.truncated = true;
      decision.source = data_source;
      decision.at = e.data_start;
      std::vector<Claim> claims = candidates;
      if (candidates.empty()) claims.push_back({bound, bound_source, bound_at});
      decision.warnings.push_back(fmt::format(
          "truncated file: {}{} frames, but the file holds {} complete frame{} ({} bytes each from byte {}; the file "
          "ends at byte {}); {} frame{} read",
          Describe(claims), candidates.empty() ? " (at least)" : "", loose, loose == 1 ? "" : "s", e.frame_bytes,
          e.data_start, e.file_size, loose, loose == 1 ? " was" : "s were"));
    }
  } else {
    // Nothing declares a count (header last frame before its first, no parameters).
    decision.count = no_data ? 0 : strict;
    decision.source = data_source;
    decision.at = e.data_start;
    if (!no_data)
      decision.warnings.push_back(fmt::format("no usable frame count (header words 4 and 5 say frames {} to {}, no "
                                              "POINT:FRAMES or TRIAL); the data's length gives {} frames",
                                              e.header_first, e.header_last, strict));
  }

  if (!decision.truncated && decision.warnings.empty()) {
    // A lower bound agrees with any count at or above it (a long file's saturated header words).
    std::vector<Claim> all = exact;
    const bool disagree = bound > decision.count || std::any_of(all.begin(), all.end(), [&](const Claim& c) {
                            return c.count != decision.count;
                          });
    if (bound > 0) all.push_back({bound, bound_source + " (at least)", bound_at});
    if (disagree) {
      std::string data = no_data ? "" : fmt::format(", the data hold {} complete frames", strict);
      decision.warnings.push_back(fmt::format("frame counts disagree: {}{}; {} frames were read (from {}){}",
                                              Describe(all), data, decision.count, decision.source,
                                              ignored.empty() ? "" : "; counts below the lower bound were ignored"));
    } else if (!no_data && strict > decision.count &&
               e.data_start + strict * e.frame_bytes > PaddedEnd(e.data_start + decision.count * e.frame_bytes)) {
      // More than the last block's padding (files are written in whole 512-byte blocks, and the
      // padding need not be zeros: c3d.org's Eb015pi.c3d holds "451 frames" for 450 that way).
      decision.warnings.push_back(fmt::format("the data hold {} complete frames, {} more than the {} declared ({}); "
                                              "only the declared frames were read",
                                              strict, strict - decision.count, decision.count, decision.source));
    }
  }
  decision.first_frame = std::max<std::uint64_t>(e.header_first, 1);
  if ((!header_ordered || e.header_last == kSaturated) && trial_valid) decision.first_frame = *e.trial_start;
  return decision;
}

}  // namespace facecap::io::c3d
