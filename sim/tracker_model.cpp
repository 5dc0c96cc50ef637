#include "sim/tracker_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/options.h"

namespace facecap::sim {
namespace {

// Gap starts per second per marker at zero opening/turn, and how strongly opening and turning
// raise that rate. Chosen so a default 3 s sentence has a few short gaps on the lips and chin.
struct GapRates {
  double base_hz, opening_gain, turn_gain;
};
GapRates RatesFor(GapLevel level) {
  switch (level) {
    case GapLevel::kNone: return {0, 0, 0};
    case GapLevel::kDefault: return {0.03, 6.0, 8.0};
    case GapLevel::kHeavy: return {0.15, 10.0, 15.0};
  }
  return {0, 0, 0};
}

void CutGap(core::Take& take, TrackerLog& log, int marker, std::int64_t first, std::int64_t frames,
            const char* cause) {
  frames = std::min(frames, take.frame_count() - first);
  if (frames <= 0) return;
  for (std::int64_t f = first; f < first + frames; ++f) take.SetMissing(f, marker);
  log.gaps.push_back({marker, first, frames, cause});
}

}  // namespace

const char* ToString(GapLevel level) {
  switch (level) {
    case GapLevel::kNone: return "none";
    case GapLevel::kDefault: return "default";
    case GapLevel::kHeavy: return "heavy";
  }
  return "default";
}

bool ParseGapLevel(const std::string& text, GapLevel& level) {
  for (GapLevel candidate : {GapLevel::kNone, GapLevel::kDefault, GapLevel::kHeavy})
    if (text == ToString(candidate)) {
      level = candidate;
      return true;
    }
  return false;
}

void TrackerOptions::Check() const {
  CheckOption(std::isfinite(noise_mm) && noise_mm >= 0, "tracker", "noise_mm", noise_mm, "must be >= 0");
  CheckOption(min_gap_s > 0, "tracker", "min_gap_s", min_gap_s, "must be > 0");
  CheckOption(max_gap_s >= min_gap_s, "tracker", "max_gap_s", max_gap_s, "must be >= min_gap_s");
  CheckOption(drop_fraction >= 0 && drop_fraction < 0.5, "tracker", "drop_fraction", drop_fraction,
              "must be in [0, 0.5)");
  CheckOption(ghost_rate_hz >= 0, "tracker", "ghost_rate_hz", ghost_rate_hz, "must be >= 0");
  CheckOption(swap_rate_hz >= 0, "tracker", "swap_rate_hz", swap_rate_hz, "must be >= 0");
}

TrackerLog ApplyTracker(core::Take& take, const OcclusionContext& context, const TrackerOptions& options,
                        std::mt19937_64& rng) {
  options.Check();
  TrackerLog log;
  const std::int64_t frames = take.frame_count();
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> cameras(0x03, 0x7f);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < take.marker_count(); ++m) {
      if (!take.IsPresent(f, m)) continue;
      const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
      take.Position(f, m) += (options.noise_mm * n).cast<float>();
      // A residual tracks the noise it reports on: the RMS of the 3D error, never below 0.05 mm.
      take.residuals(f, m) = static_cast<float>(std::max(0.05, options.noise_mm * n.norm() / std::sqrt(3.0)));
      take.camera_masks(f, m) = static_cast<std::uint8_t>(cameras(rng));
      take.flags(f, m) = core::kMeasured;
    }

  const GapRates rates = RatesFor(options.gaps);
  if (rates.base_hz > 0 && frames > 0) {
    double max_opening = 1e-9;
    for (double opening : context.mouth_opening_mm) max_opening = std::max(max_opening, opening);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    auto gap_frames = [&] {
      // Log-uniform length: many short gaps, a few long ones, as trackers produce.
      const double seconds = options.min_gap_s * std::pow(options.max_gap_s / options.min_gap_s, uniform(rng));
      return std::max<std::int64_t>(1, std::llround(seconds * take.rate_hz));
    };
    auto opening_at = [&](std::int64_t f) {
      return f < static_cast<std::int64_t>(context.mouth_opening_mm.size()) ? context.mouth_opening_mm[f] / max_opening : 0.0;
    };
    auto yaw_at = [&](std::int64_t f) {
      return f < static_cast<std::int64_t>(context.yaw_rad.size()) ? context.yaw_rad[f] : 0.0;
    };
    const double dt = 1.0 / take.rate_hz;
    for (int marker : context.mouth_markers)
      for (std::int64_t f = 0; f < frames; ++f) {
        const double wide = std::pow(opening_at(f), 4);  // only the widest openings hide the lips
        if (uniform(rng) < rates.base_hz * (1 + rates.opening_gain * wide) * dt) {
          const std::int64_t length = gap_frames();
          CutGap(take, log, marker, f, length, "mouth opening");
          f += length;
        }
      }
    // Turning the face to its left (positive yaw) hides its right side from cameras in front.
    for (int side = 0; side < 2; ++side)
      for (int marker : side == 0 ? context.right_markers : context.left_markers)
        for (std::int64_t f = 0; f < frames; ++f) {
          const double turn = std::max(0.0, (side == 0 ? 1.0 : -1.0) * yaw_at(f) - 0.12);  // beyond ~7°
          if (turn > 0 && uniform(rng) < rates.base_hz * rates.turn_gain * turn * 10 * dt) {
            const std::int64_t length = gap_frames();
            CutGap(take, log, marker, f, length, "head turn");
            f += length;
          }
        }
  }
  if (options.drop_fraction > 0) {
    std::bernoulli_distribution dropped(options.drop_fraction);
    for (std::int64_t f = 0; f < frames; ++f)
      if (dropped(rng)) {
        for (int m = 0; m < take.marker_count(); ++m) take.SetMissing(f, m);
        log.dropped_frames.push_back(f);
      }
  }
  std::sort(log.gaps.begin(), log.gaps.end(), [](const GapRecord& a, const GapRecord& b) {
    return a.marker != b.marker ? a.marker < b.marker : a.first_frame < b.first_frame;
  });
  return log;
}

namespace {

struct Fragment {
  int marker;
  std::int64_t first, frames;
};

std::vector<Fragment> SplitAtGaps(const core::Take& take) {
  std::vector<Fragment> fragments;
  for (int m = 0; m < take.marker_count(); ++m) {
    std::int64_t start = -1;
    for (std::int64_t f = 0; f <= take.frame_count(); ++f) {
      const bool present = f < take.frame_count() && take.IsPresent(f, m);
      if (present && start < 0) start = f;
      if (!present && start >= 0) {
        fragments.push_back({m, start, f - start});
        start = -1;
      }
    }
  }
  return fragments;
}

}  // namespace

core::Take MakeUnlabelled(const core::Take& labelled, const TrackerOptions& options, std::mt19937_64& rng,
                          std::vector<TrackTruth>* truth) {
  options.Check();
  std::vector<Fragment> fragments = SplitAtGaps(labelled);
  const std::int64_t frames = labelled.frame_count();
  const double seconds = labelled.duration_s();
  std::uniform_real_distribution<double> uniform(0.0, 1.0);

  // Swaps: at a random frame of a fragment, the nearest other marker's fragment through that
  // frame exchanges tails with it — the two tracks cross, as when a tracker confuses neighbours.
  struct Source {
    int marker;
    std::int64_t first, frames;
    int tail_marker;            // marker whose samples fill the track from `switch_frame` on
    std::int64_t switch_frame;  // first + frames when there is no swap
  };
  std::vector<Source> sources;
  for (const auto& fragment : fragments)
    sources.push_back({fragment.marker, fragment.first, fragment.frames, fragment.marker, fragment.first + fragment.frames});
  std::poisson_distribution<int> swap_count(options.swap_rate_hz * seconds);
  const int swaps = labelled.marker_count() > 1 ? swap_count(rng) : 0;
  for (int s = 0; s < swaps && !sources.empty(); ++s) {
    const std::size_t ia = static_cast<std::size_t>(uniform(rng) * sources.size()) % sources.size();
    if (sources[ia].frames < 4 || sources[ia].tail_marker != sources[ia].marker) continue;
    const std::int64_t at = sources[ia].first + 1 + static_cast<std::int64_t>(uniform(rng) * (sources[ia].frames - 2));
    std::size_t ib = sources.size();
    double best = 1e30;
    for (std::size_t j = 0; j < sources.size(); ++j) {
      const Source& b = sources[j];
      if (j == ia || b.marker == sources[ia].marker || b.tail_marker != b.marker || at <= b.first ||
          at >= b.first + b.frames)
        continue;
      const double d = (labelled.Position(at, b.marker) - labelled.Position(at, sources[ia].marker)).norm();
      if (d < best) best = d, ib = j;
    }
    if (ib == sources.size()) continue;
    Source& a = sources[ia];
    Source& b = sources[ib];
    const std::int64_t end_a = a.first + a.frames, end_b = b.first + b.frames;
    a.tail_marker = b.marker;
    b.tail_marker = a.marker;
    a.switch_frame = b.switch_frame = at;
    a.frames = end_b - a.first;
    b.frames = end_a - b.first;
  }

  std::poisson_distribution<int> ghost_count(options.ghost_rate_hz * seconds);
  const int ghosts = frames > 2 ? ghost_count(rng) : 0;
  std::vector<std::size_t> order(sources.size() + static_cast<std::size_t>(ghosts));
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);

  std::vector<std::string> names;
  for (std::size_t i = 0; i < order.size(); ++i) names.push_back("U" + std::to_string(i + 1));
  core::Take unlabelled(names, frames, labelled.rate_hz);
  unlabelled.first_frame = labelled.first_frame;
  unlabelled.analog = labelled.analog;
  unlabelled.events = labelled.events;
  unlabelled.metadata = labelled.metadata;
  unlabelled.metadata["labelling"] = "unlabelled";
  if (truth) truth->assign(order.size(), TrackTruth{});
  std::normal_distribution<double> step(0.0, 0.3);
  for (std::size_t track = 0; track < order.size(); ++track) {
    const std::size_t source = order[track];
    if (source < sources.size()) {
      const Source& s = sources[source];
      for (std::int64_t f = s.first; f < s.first + s.frames; ++f) {
        const int from = f < s.switch_frame ? s.marker : s.tail_marker;
        unlabelled.Position(f, static_cast<int>(track)) = labelled.Position(f, from);
        unlabelled.residuals(f, static_cast<int>(track)) = labelled.residuals(f, from);
        unlabelled.camera_masks(f, static_cast<int>(track)) = labelled.camera_masks(f, from);
        unlabelled.flags(f, static_cast<int>(track)) = core::kMeasured;
      }
      if (truth) {
        const bool swapped = s.tail_marker != s.marker;
        (*truth)[track] = {names[track], s.marker, s.first, s.frames, swapped ? s.tail_marker : -1,
                           swapped ? s.switch_frame : -1};
      }
    } else {
      // A ghost: a reflection wandering near a random marker for 0.1–0.5 s.
      const std::int64_t length = std::max<std::int64_t>(2, std::llround((0.1 + 0.4 * uniform(rng)) * labelled.rate_hz));
      const std::int64_t first = static_cast<std::int64_t>(uniform(rng) * std::max<std::int64_t>(1, frames - length));
      const int near = static_cast<int>(uniform(rng) * labelled.marker_count()) % std::max(1, labelled.marker_count());
      Eigen::Vector3f offset(static_cast<float>(20 * (uniform(rng) - 0.5)), static_cast<float>(20 * (uniform(rng) - 0.5)),
                             static_cast<float>(20 * (uniform(rng) - 0.5)));
      for (std::int64_t f = first; f < std::min(frames, first + length); ++f) {
        if (labelled.marker_count() == 0 || !labelled.IsPresent(f, near)) continue;
        offset += Eigen::Vector3f(static_cast<float>(step(rng)), static_cast<float>(step(rng)), static_cast<float>(step(rng)));
        unlabelled.Position(f, static_cast<int>(track)) = labelled.Position(f, near) + offset;
        unlabelled.residuals(f, static_cast<int>(track)) = 1.5f;
        unlabelled.camera_masks(f, static_cast<int>(track)) = 0x03;
        unlabelled.flags(f, static_cast<int>(track)) = core::kMeasured;
      }
      if (truth) (*truth)[track] = {names[track], -1, first, length, -1, -1};
    }
  }
  return unlabelled;
}

}  // namespace facecap::sim
