#include "sim/tracker_artefacts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "core/options.h"

namespace facecap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kOwner = "tracker_artefacts";

Eigen::Vector3d RandomDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  do v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  while (v.norm() < 1e-6);
  return v.normalized();
}

// Far cheek: per side, lost from the first frame beyond the loss angle until back within the
// return angle. Positive yaw turns the face to its left, hiding its right side.
void LoseFarCheek(core::Take& take, std::span<const double> yaw_rad, const ArtefactMarkers& markers,
                  const TrackerArtefactOptions& options, TrackerLog& log, std::vector<ArtefactRecord>& records) {
  const double lose = options.cheek_loss_yaw_deg * kPi / 180.0, back = options.cheek_return_yaw_deg * kPi / 180.0;
  const std::int64_t frames = std::min<std::int64_t>(take.frame_count(), static_cast<std::int64_t>(yaw_rad.size()));
  for (int side = 0; side < 2; ++side) {
    const std::vector<int>& cheek = side == 0 ? markers.right_cheek : markers.left_cheek;
    if (cheek.empty()) continue;
    const double sign = side == 0 ? 1.0 : -1.0;
    std::int64_t start = -1;
    for (std::int64_t f = 0; f <= frames; ++f) {
      const double turn = f < frames ? sign * yaw_rad[static_cast<std::size_t>(f)] : -1e9;
      if (start < 0 && turn > lose) start = f;
      if (start >= 0 && turn < back) {
        records.push_back({"far cheek", start, f - start, cheek, 0.0, 0.0});
        for (int m : cheek) {
          std::int64_t run = -1;  // runs of samples this loss removed (already missing ones are other gaps)
          for (std::int64_t g = start; g <= f; ++g) {
            const bool lost_here = g < f && take.IsPresent(g, m);
            if (lost_here) {
              take.SetMissing(g, m);
              if (run < 0) run = g;
            } else if (run >= 0) {
              log.gaps.push_back({m, run, g - run, "far cheek"});
              run = -1;
            }
          }
        }
        start = -1;
      }
    }
  }
}

struct Busy {  // frames a marker already carries an artefact (swaps and spikes do not overlap)
  std::vector<std::vector<char>> marker_frames;
  bool Any(int m, std::int64_t first, std::int64_t frames) const {
    for (std::int64_t f = first; f < first + frames; ++f)
      if (marker_frames[static_cast<std::size_t>(m)][static_cast<std::size_t>(f)]) return true;
    return false;
  }
  void Mark(int m, std::int64_t first, std::int64_t frames) {
    for (std::int64_t f = first; f < first + frames; ++f) marker_frames[static_cast<std::size_t>(m)][static_cast<std::size_t>(f)] = 1;
  }
};

void SwapLips(core::Take& take, const Eigen::MatrixXd& head, const ArtefactMarkers& markers,
              const TrackerArtefactOptions& options, Busy& busy, std::vector<ArtefactRecord>& records,
              std::mt19937_64& rng) {
  const std::int64_t frames = std::min<std::int64_t>(take.frame_count(), head.rows());
  if (frames < 3) return;
  std::bernoulli_distribution swaps(options.swap_probability);
  std::uniform_int_distribution<int> length(options.swap_min_frames, options.swap_max_frames);
  for (std::size_t x = 0; x < markers.lips.size(); ++x)
    for (std::size_t y = x + 1; y < markers.lips.size(); ++y) {
      const int a = markers.lips[x], b = markers.lips[y];
      auto distance = [&](std::int64_t f) {
        return (head.row(f).segment<3>(3 * a) - head.row(f).segment<3>(3 * b)).norm();
      };
      bool in_closure = false;
      for (std::int64_t f = 1; f + 1 < frames; ++f) {
        const double d = distance(f);
        const double closing_mm_s = -(distance(f + 1) - distance(f - 1)) / 2 * take.rate_hz;
        const bool closing = d < options.swap_distance_mm && closing_mm_s > options.swap_closing_mm_s;
        // One decision per closure: its first frame.
        if (closing && !in_closure) {
          const bool swapped = swaps(rng);
          const std::int64_t n = std::min<std::int64_t>(length(rng), frames - f);
          if (swapped && !busy.Any(a, f, n) && !busy.Any(b, f, n)) {
            for (std::int64_t g = f; g < f + n; ++g) take.ExchangeSamples(g, a, b);  // AIM giving two markers each other's label
            busy.Mark(a, f, n);
            busy.Mark(b, f, n);
            records.push_back({"swap", f, n, {a, b}, d, 0.0});
          }
        }
        in_closure = closing;
      }
    }
}

void Spikes(core::Take& take, const ArtefactMarkers& markers, const TrackerArtefactOptions& options, Busy& busy,
            std::vector<ArtefactRecord>& records, std::mt19937_64& rng) {
  const std::int64_t frames = take.frame_count();
  if (markers.lips.empty() || frames < 1) return;
  std::poisson_distribution<int> count(options.spike_rate_hz * take.duration_s());
  std::uniform_int_distribution<std::size_t> which(0, markers.lips.size() - 1);
  std::uniform_int_distribution<std::int64_t> start(0, frames - 1);
  std::uniform_int_distribution<int> length(1, options.spike_max_frames);
  std::uniform_real_distribution<double> size(options.spike_min_mm, options.spike_max_mm);
  std::normal_distribution<double> wobble(0.0, 0.2);  // the reflection is measured with noise too
  const int spikes = count(rng);
  for (int s = 0; s < spikes; ++s) {
    const int m = markers.lips[which(rng)];
    const std::int64_t first = start(rng);
    const std::int64_t n = std::min<std::int64_t>(length(rng), frames - first);
    const double mm = size(rng);
    const Eigen::Vector3d offset = mm * RandomDirection(rng);
    // Two reflections back to back on one marker would be one longer one: keep 3 frames between.
    const std::int64_t guard_first = std::max<std::int64_t>(0, first - 3), guard_end = std::min(frames, first + n + 3);
    if (busy.Any(m, guard_first, guard_end - guard_first)) continue;
    bool any = false;
    for (std::int64_t f = first; f < first + n; ++f) {
      if (!take.IsPresent(f, m)) continue;
      const Eigen::Vector3d noise(wobble(rng), wobble(rng), wobble(rng));
      take.Position(f, m) += (offset + noise).cast<float>();
      any = true;
    }
    if (!any) continue;
    busy.Mark(m, first, n);
    records.push_back({"spike", first, n, {m}, mm, 0.0});
  }
}

void Jumps(core::Take& take, const TrackerArtefactOptions& options, std::vector<ArtefactRecord>& records,
           std::mt19937_64& rng) {
  const std::int64_t frames = take.frame_count();
  if (frames < 1 || take.marker_count() == 0) return;
  std::poisson_distribution<int> count(options.jump_rate_hz * take.duration_s());
  std::uniform_int_distribution<std::int64_t> start(0, frames - 1);
  std::uniform_int_distribution<int> length(1, options.jump_max_frames);
  std::uniform_real_distribution<double> shift(options.jump_min_mm, options.jump_max_mm);
  std::uniform_real_distribution<double> turn(options.jump_min_deg, options.jump_max_deg);
  std::vector<char> jumped(static_cast<std::size_t>(frames), 0);
  const int jumps = count(rng);
  for (int j = 0; j < jumps; ++j) {
    const std::int64_t first = start(rng);
    const std::int64_t n = std::min<std::int64_t>(length(rng), frames - first);
    const double mm = shift(rng), deg = turn(rng);
    const Eigen::Vector3d translation = mm * RandomDirection(rng);
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(deg * kPi / 180.0, RandomDirection(rng)).toRotationMatrix();
    bool overlaps = false;
    for (std::int64_t f = std::max<std::int64_t>(0, first - 1); f < std::min(frames, first + n + 1); ++f)
      overlaps = overlaps || jumped[static_cast<std::size_t>(f)];
    if (overlaps) continue;  // two bumps in a row would be one
    // The calibration moved, not the face: one motion about the face's centre for every marker.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int present = 0;
    for (int m = 0; m < take.marker_count(); ++m)
      if (take.IsPresent(first, m)) centre += take.Position(first, m).cast<double>(), ++present;
    if (present == 0) continue;
    centre /= present;
    for (std::int64_t f = first; f < first + n; ++f) {
      jumped[static_cast<std::size_t>(f)] = 1;
      for (int m = 0; m < take.marker_count(); ++m) {
        if (!take.IsPresent(f, m)) continue;
        const Eigen::Vector3d p = take.Position(f, m).cast<double>();
        take.Position(f, m) = (rotation * (p - centre) + centre + translation).cast<float>();
      }
    }
    records.push_back({"jump", first, n, {}, mm, deg});
  }
}

}  // namespace

void TrackerArtefactOptions::Check() const {
  CheckOption(swap_distance_mm > 0 && swap_distance_mm <= 100, kOwner, "swap_distance_mm", swap_distance_mm,
              "must be in (0, 100]");
  CheckOption(swap_closing_mm_s >= 0, kOwner, "swap_closing_mm_s", swap_closing_mm_s, "must be >= 0");
  CheckOption(swap_probability >= 0 && swap_probability <= 1, kOwner, "swap_probability", swap_probability,
              "must be in [0, 1]");
  CheckOption(swap_min_frames >= 1, kOwner, "swap_min_frames", swap_min_frames, "must be >= 1");
  CheckOption(swap_max_frames >= swap_min_frames, kOwner, "swap_max_frames", swap_max_frames,
              "must be >= swap_min_frames");
  CheckOption(std::isfinite(spike_rate_hz) && spike_rate_hz >= 0 && spike_rate_hz <= 50, kOwner, "spike_rate_hz",
              spike_rate_hz, "must be in [0, 50]");
  CheckOption(spike_min_mm > 0, kOwner, "spike_min_mm", spike_min_mm, "must be > 0");
  CheckOption(spike_max_mm >= spike_min_mm && spike_max_mm <= 100, kOwner, "spike_max_mm", spike_max_mm,
              "must be in [spike_min_mm, 100]");
  CheckOption(spike_max_frames >= 1 && spike_max_frames <= 60, kOwner, "spike_max_frames", spike_max_frames,
              "must be in [1, 60]");
  CheckOption(cheek_loss_yaw_deg > 0 && cheek_loss_yaw_deg <= 90, kOwner, "cheek_loss_yaw_deg", cheek_loss_yaw_deg,
              "must be in (0, 90]");
  CheckOption(cheek_return_yaw_deg >= 0 && cheek_return_yaw_deg <= cheek_loss_yaw_deg, kOwner, "cheek_return_yaw_deg",
              cheek_return_yaw_deg, "must be in [0, cheek_loss_yaw_deg]");
  CheckOption(std::isfinite(jump_rate_hz) && jump_rate_hz >= 0 && jump_rate_hz <= 10, kOwner, "jump_rate_hz",
              jump_rate_hz, "must be in [0, 10]");
  CheckOption(jump_min_mm >= 0, kOwner, "jump_min_mm", jump_min_mm, "must be >= 0");
  CheckOption(jump_max_mm >= jump_min_mm && jump_max_mm <= 50, kOwner, "jump_max_mm", jump_max_mm,
              "must be in [jump_min_mm, 50]");
  CheckOption(jump_min_deg >= 0, kOwner, "jump_min_deg", jump_min_deg, "must be >= 0");
  CheckOption(jump_max_deg >= jump_min_deg && jump_max_deg <= 10, kOwner, "jump_max_deg", jump_max_deg,
              "must be in [jump_min_deg, 10]");
  CheckOption(jump_max_frames >= 1 && jump_max_frames <= 60, kOwner, "jump_max_frames", jump_max_frames,
              "must be in [1, 60]");
}

const core::OptionTable<TrackerArtefactOptions>& TrackerArtefactOptionTable() {
  static const core::OptionTable<TrackerArtefactOptions> table = [] {
    using O = TrackerArtefactOptions;
    core::OptionTable<O> t(kOwner);
    t.Add("enabled", &O::enabled, "--artefacts",
          "Realistic actor: label swaps, lip reflections, far-cheek loss and calibration jumps in the labelled stream "
          "(--no-artefacts leaves them out)");
    t.Add("swap_distance_mm", &O::swap_distance_mm, "--swap-distance",
          "Two outer-lip markers closer than this (true positions) can swap labels").Unit("mm").Above(0).AtMost(100);
    t.Add("swap_closing_mm_s", &O::swap_closing_mm_s, "--swap-closing-speed",
          "… when their distance shrinks faster than this").Unit("mm/s").AtLeast(0);
    t.Add("swap_probability", &O::swap_probability, "--swap-probability",
          "Share of such fast closures whose labels swap").AtLeast(0).AtMost(1);
    t.Add("swap_min_frames", &O::swap_min_frames, "--swap-min-frames", "Shortest swap").Unit("frames").AtLeast(1);
    t.Add("swap_max_frames", &O::swap_max_frames, "--swap-max-frames", "Longest swap").Unit("frames").AtLeast(1);
    t.Add("spike_rate_hz", &O::spike_rate_hz, "--spike-rate",
          "Reflections near the lips taken for a lip marker, per second of take").Unit("Hz").AtLeast(0).AtMost(50);
    t.Add("spike_min_mm", &O::spike_min_mm, "--spike-min", "Smallest spike offset").Unit("mm").Above(0);
    t.Add("spike_max_mm", &O::spike_max_mm, "--spike-max", "Largest spike offset").Unit("mm").Above(0).AtMost(100);
    t.Add("spike_max_frames", &O::spike_max_frames, "--spike-max-frames", "Longest spike")
        .Unit("frames").AtLeast(1).AtMost(60);
    t.Add("cheek_loss_yaw_deg", &O::cheek_loss_yaw_deg, "--cheek-loss-yaw",
          "The far cheek (5.1/5.3 or 5.2/5.4) is lost while the head turns beyond this").Unit("deg").Above(0).AtMost(90);
    t.Add("cheek_return_yaw_deg", &O::cheek_return_yaw_deg, "--cheek-return-yaw",
          "… until the turn comes back within this").Unit("deg").AtLeast(0).AtMost(90);
    t.Add("jump_rate_hz", &O::jump_rate_hz, "--jump-rate",
          "Calibration bumps moving every marker by one rigid motion, per second of take").Unit("Hz").AtLeast(0).AtMost(10);
    t.Add("jump_min_mm", &O::jump_min_mm, "--jump-min", "Smallest jump translation").Unit("mm").AtLeast(0);
    t.Add("jump_max_mm", &O::jump_max_mm, "--jump-max", "Largest jump translation").Unit("mm").AtLeast(0).AtMost(50);
    t.Add("jump_min_deg", &O::jump_min_deg, "--jump-min-rotation", "Smallest jump rotation").Unit("deg").AtLeast(0);
    t.Add("jump_max_deg", &O::jump_max_deg, "--jump-max-rotation", "Largest jump rotation")
        .Unit("deg").AtLeast(0).AtMost(10);
    t.Add("jump_max_frames", &O::jump_max_frames, "--jump-max-frames", "Longest jump")
        .Unit("frames").AtLeast(1).AtMost(60);
    return t;
  }();
  return table;
}

ArtefactMarkers ArtefactMarkers::FromLayout(const core::MarkerLayout& layout) {
  ArtefactMarkers markers;
  for (const char* point : {"8.1", "8.2", "8.3", "8.4", "8.5", "8.6", "8.7", "8.8"})
    if (int m = layout.FindFeaturePoint(point); m >= 0) markers.lips.push_back(m);
  for (const char* point : {"5.1", "5.3"})
    if (int m = layout.FindFeaturePoint(point); m >= 0) markers.left_cheek.push_back(m);
  for (const char* point : {"5.2", "5.4"})
    if (int m = layout.FindFeaturePoint(point); m >= 0) markers.right_cheek.push_back(m);
  return markers;
}

std::vector<ArtefactRecord> ApplyTrackerArtefacts(core::Take& take, const Eigen::MatrixXd& markers_head,
                                                  std::span<const double> yaw_rad, const ArtefactMarkers& markers,
                                                  const TrackerArtefactOptions& options, TrackerLog& log,
                                                  std::mt19937_64& rng) {
  options.Check();
  std::vector<ArtefactRecord> records;
  if (!options.enabled) return records;
  LoseFarCheek(take, yaw_rad, markers, options, log, records);
  std::sort(log.gaps.begin(), log.gaps.end(), [](const GapRecord& a, const GapRecord& b) {
    return a.marker != b.marker ? a.marker < b.marker : a.first_frame < b.first_frame;
  });
  Busy busy{std::vector<std::vector<char>>(static_cast<std::size_t>(take.marker_count()),
                                           std::vector<char>(static_cast<std::size_t>(take.frame_count()), 0))};
  SwapLips(take, markers_head, markers, options, busy, records, rng);
  Spikes(take, markers, options, busy, records, rng);
  Jumps(take, options, records, rng);
  return records;
}

std::string ArtefactsCsv(const std::vector<ArtefactRecord>& records, const core::MarkerLayout& layout,
                         std::int64_t first_frame_number) {
  std::string csv = "kind,first_frame,frames,markers,magnitude_mm,rotation_deg\n";
  char number[64];
  for (const auto& r : records) {
    std::string names;
    for (int m : r.markers) names += (names.empty() ? "" : "+") + layout.markers[static_cast<std::size_t>(m)].name;
    if (r.markers.empty()) names = "all";
    std::snprintf(number, sizeof number, "%.3f,%.3f", r.magnitude, r.rotation_deg);
    csv += r.kind + "," + std::to_string(first_frame_number + r.first_frame) + "," + std::to_string(r.frames) + "," +
           names + "," + number + "\n";
  }
  return csv;
}

}  // namespace facecap::sim
