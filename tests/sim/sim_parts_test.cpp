// The simulator's parts on their own: head motion bounds, the tracker model (noise, gaps,
// unlabelled fragments, ghosts, swaps), the actor's geometry and the sync signal helpers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "sim/actor.h"
#include "sim/aligner_errors.h"
#include "sim/head_motion.h"
#include "sim/sync_signal.h"
#include "sim/tracker_model.h"
#include "tests/test_support.h"

namespace facecap::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(HeadMotion, StaysWithinItsBoundsAndNodsOnStress) {
  auto rng = test::Rng(1);
  HeadMotionOptions options;
  std::vector<HeadAngles> angles;
  const std::vector<double> nods = {2.0};
  const auto poses = GenerateHeadMotion(60 * 20, 60.0, nods, options, rng, &angles);
  ASSERT_EQ(poses.size(), 1200u);
  double max_yaw = 0, max_pitch = 0, max_shift = 0;
  for (std::size_t f = 0; f < poses.size(); ++f) {
    max_yaw = std::max(max_yaw, std::abs(angles[f].yaw));
    max_pitch = std::max(max_pitch, std::abs(angles[f].pitch));
    max_shift = std::max(max_shift, (poses[f].translation - options.lab_position_mm).cwiseAbs().maxCoeff());
    EXPECT_NEAR(poses[f].rotation.determinant(), 1.0, 1e-12);
  }
  EXPECT_LE(max_yaw, 15 * kDeg + 1e-12);
  EXPECT_LE(max_pitch, 15 * kDeg + 1e-12);
  EXPECT_LE(max_shift, 30.0 + 1e-9);
  EXPECT_GT(max_yaw, 3 * kDeg);  // it does sway
  // The nod: pitch at the stressed time is lower than 0.5 s around it would predict.
  auto rng_no_nod = test::Rng(1);
  std::vector<HeadAngles> without;
  GenerateHeadMotion(60 * 20, 60.0, {}, options, rng_no_nod, &without);
  EXPECT_NEAR(angles[120].pitch - without[120].pitch, -3 * kDeg, 1e-9);
  EXPECT_NEAR(angles[300].pitch - without[300].pitch, 0.0, 1e-9);
  // Upright facing +y: the nose (head +z) points along lab +y, head up along lab +z.
  const Eigen::Matrix3d upright = LabFromHeadUpright();
  EXPECT_EQ(upright * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY());
  EXPECT_EQ(upright * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ());
}

core::Take StillTake(int markers, std::int64_t frames) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("m" + std::to_string(m));
  core::Take take(names, frames, 60.0);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) take.Position(f, m) = Eigen::Vector3f(30.0f * m, 0, 1000);
  return take;
}

TEST(TrackerModel, NoiseHasTheRequestedSigma) {
  core::Take take = StillTake(10, 3000);
  const core::Take truth = take;
  TrackerOptions options;
  options.gaps = GapLevel::kNone;
  options.drop_fraction = 0;
  auto rng = test::Rng(2);
  const TrackerLog log = ApplyTracker(take, {}, options, rng);
  EXPECT_TRUE(log.gaps.empty());
  EXPECT_TRUE(log.dropped_frames.empty());
  const double rms = std::sqrt((take.positions - truth.positions).cast<double>().squaredNorm() / take.positions.size());
  EXPECT_NEAR(rms, 0.2, 0.005);
  EXPECT_EQ(take.flags(5, 5), core::kMeasured);
  EXPECT_GT(take.residuals(5, 5), 0.0f);
  EXPECT_NE(take.camera_masks(5, 5), 0);
}

TEST(TrackerModel, WideOpeningsHideTheMouthMarkersAndDropsBlankFrames) {
  core::Take take = StillTake(4, 6000);
  std::vector<double> opening(6000, 0.0), yaw(6000, 0.0);
  for (std::size_t f = 3000; f < 6000; ++f) opening[f] = 10.0;  // mouth wide open in the second half
  OcclusionContext context{opening, yaw, {0}, {}, {}};
  TrackerOptions options;
  options.drop_fraction = 0.01;
  auto rng = test::Rng(3);
  const TrackerLog log = ApplyTracker(take, context, options, rng);
  int first_half = 0, second_half = 0;
  for (const auto& gap : log.gaps) {
    EXPECT_EQ(gap.marker, 0);
    EXPECT_EQ(gap.cause, "mouth opening");
    EXPECT_GE(gap.frames, 3);   // 50 ms at 60 Hz
    EXPECT_LE(gap.frames, 60);  // 1 s
    (gap.first_frame < 3000 ? first_half : second_half)++;
  }
  EXPECT_GT(second_half, 3 * std::max(first_half, 1));
  EXPECT_NEAR(static_cast<double>(log.dropped_frames.size()), 60.0, 30.0);
  for (std::int64_t f : log.dropped_frames)
    for (int m = 0; m < 4; ++m) EXPECT_FALSE(take.IsPresent(f, m));
}

TEST(TrackerModel, UnlabelledStreamIsTheLabelledOneCutShuffledAndHaunted) {
  core::Take take = StillTake(6, 600);
  for (std::int64_t f = 100; f < 130; ++f) take.SetMissing(f, 2);
  for (std::int64_t f = 0; f < 600; ++f)
    for (int m = 0; m < 6; ++m)
      if (take.IsPresent(f, m)) take.Position(f, m).y() = static_cast<float>(f);  // moving, distinct markers
  TrackerOptions options;
  options.swap_rate_hz = 0;
  options.ghost_rate_hz = 0.5;
  auto rng = test::Rng(4);
  std::vector<TrackTruth> truth;
  const core::Take unlabelled = MakeUnlabelled(take, options, rng, &truth);
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(unlabelled.marker_count()));
  int fragments = 0, ghosts = 0;
  std::int64_t samples = 0;
  for (int track = 0; track < unlabelled.marker_count(); ++track) {
    const TrackTruth& t = truth[static_cast<std::size_t>(track)];
    EXPECT_EQ(unlabelled.marker_names[static_cast<std::size_t>(track)], "U" + std::to_string(track + 1));
    if (t.marker < 0) {
      ++ghosts;
      continue;
    }
    ++fragments;
    for (std::int64_t f = t.first_frame; f < t.first_frame + t.frames; ++f) {
      ASSERT_EQ(unlabelled.Position(f, track), take.Position(f, t.marker));
      ++samples;
    }
  }
  EXPECT_EQ(fragments, 7);  // six markers, one of them broken in two by its gap
  EXPECT_GE(ghosts, 1);
  EXPECT_EQ(samples, 6 * 600 - 30);
}

TEST(TrackerModel, SwapsCrossTwoTracks) {
  core::Take take = StillTake(2, 600);
  TrackerOptions options;
  options.swap_rate_hz = 0.2;
  options.ghost_rate_hz = 0;
  auto rng = test::Rng(5);
  std::vector<TrackTruth> truth;
  const core::Take unlabelled = MakeUnlabelled(take, options, rng, &truth);
  ASSERT_EQ(unlabelled.marker_count(), 2);
  const TrackTruth& a = truth[0];
  ASSERT_GE(a.tail_marker, 0) << "seeded to swap once";
  EXPECT_EQ(truth[1].tail_marker, a.marker);
  EXPECT_EQ(unlabelled.Position(a.switch_frame - 1, 0), take.Position(a.switch_frame - 1, a.marker));
  EXPECT_EQ(unlabelled.Position(a.switch_frame, 0), take.Position(a.switch_frame, a.tail_marker));
}

TEST(Actor, VariesWithTheSeedAndKeepsFapuConsistent) {
  const core::MarkerLayout base = core::MarkerLayout::Load(core::DataFile("layouts/paper29.json"));
  auto rng_a = test::Rng(6), rng_b = test::Rng(7);
  const Actor a = MakeActor(base, {}, rng_a), b = MakeActor(base, {}, rng_b);
  EXPECT_NE(a.scale, b.scale);
  EXPECT_NEAR(a.scale, 1.0, 0.06 + 1e-12);
  const int left = a.layout.FindFeaturePoint("8.3"), right = a.layout.FindFeaturePoint("8.4");
  EXPECT_DOUBLE_EQ(a.fapu.mw0, a.layout.markers[left].neutral_mm->x() - a.layout.markers[right].neutral_mm->x());
  for (int m = 0; m < base.size(); ++m) {
    const Eigen::Vector3d scaled = base.markers[m].neutral_mm->cwiseProduct(a.proportions);
    EXPECT_LE((*a.layout.markers[m].neutral_mm - scaled).norm(), 2.0 + 1e-9);
  }
  core::MarkerLayout no_neutral = base;
  no_neutral.markers[3].neutral_mm.reset();
  EXPECT_THROW(MakeActor(no_neutral, {}, rng_a), Error);
}

TEST(SyncSignal, PulsesCarrySubSampleEdgesAndTimecodesCount) {
  std::vector<float> channel(1000, 0.0f);
  SyncSignalOptions options;
  const std::vector<double> times = {0.0100125};  // between samples at 1 kHz
  AddFramePulses(times, 0.04, 1000.0, options, channel);  // a 10 ms pulse
  double area = 0;
  for (float v : channel) area += v;
  EXPECT_NEAR(area / 1000.0, 0.5 * 0.01, 1e-7);  // amplitude × width, whatever the sub-sample phase
  EXPECT_NEAR(channel[10], 0.5 * 0.9875, 1e-6);
  EXPECT_EQ(channel[9], 0.0f);
  EXPECT_EQ((SmpteTimecode{10, 0, 59, 29}.Plus(1, 30).ToString()), "10:01:00:00");
  EXPECT_EQ((SmpteTimecode{23, 59, 59, 24}.Plus(1, 25).ToString()), "00:00:00:00");
  EXPECT_EQ((SmpteTimecode{0, 0, 0, 0}.Plus(-1, 30).ToString()), "23:59:59:29");
  options.ltc_fps = 29;
  EXPECT_THROW(options.Check(), OptionsError);
}

// One long utterance: leading silence, 3 000 phones of 30, 90 or 200 ms, trailing silence.
std::vector<core::Interval> ManyPhones(std::mt19937_64& rng) {
  std::vector<core::Interval> phones = {{0.0, 0.5, ""}};
  const double lengths[] = {0.030, 0.090, 0.200};
  for (int k = 0; k < 3000; ++k) {
    const double start = phones.back().end_s;
    phones.push_back({start, start + lengths[rng() % 3], "p" + std::to_string(k)});
  }
  phones.push_back({phones.back().end_s, phones.back().end_s + 0.5, ""});
  return phones;
}

TEST(AlignerErrors, MisplaceMergeAndSplitAtTheirRatesAndKeepTheTierWhole) {
  auto rng = test::Rng(31);
  std::vector<core::Interval> phones = ManyPhones(rng);
  const std::vector<core::Interval> truth = phones;
  const sim::AlignerErrorOptions options;  // the realistic defaults
  const sim::AlignerErrorCounts counts = sim::ApplyAlignerErrors(phones, options, rng);
  // Binomial counts: within 4 σ of the rate.
  auto near_rate = [](int hits, int trials, double rate) {
    const double sigma = std::sqrt(trials * rate * (1 - rate));
    return std::abs(hits - trials * rate) <= 4 * sigma;
  };
  EXPECT_NEAR(counts.short_phones, 1000, 100);
  EXPECT_TRUE(near_rate(counts.merged, counts.short_phones, options.merge_rate)) << counts.merged << " of " << counts.short_phones;
  EXPECT_NEAR(counts.long_phones, 1000, 100);
  EXPECT_TRUE(near_rate(counts.split, counts.long_phones, options.split_rate)) << counts.split << " of " << counts.long_phones;
  // A few boundaries have no room to move 30 ms (between two 30 ms phones): a little under the rate.
  EXPECT_LE(counts.misplaced, counts.boundaries * options.misplaced_boundary_rate + 4 * std::sqrt(counts.boundaries * 0.08));
  EXPECT_GE(counts.misplaced, counts.boundaries * options.misplaced_boundary_rate * 0.6);
  EXPECT_EQ(phones.size(), truth.size() - counts.merged + counts.split);
  // Still one contiguous tier over the same span, every phone at least 1 ms, the silences kept.
  EXPECT_EQ(phones.front().label, "");
  EXPECT_EQ(phones.front().start_s, truth.front().start_s);
  EXPECT_EQ(phones.back().end_s, truth.back().end_s);
  EXPECT_EQ(phones.back().label, "");
  for (std::size_t k = 1; k < phones.size(); ++k) {
    ASSERT_EQ(phones[k].start_s, phones[k - 1].end_s) << k;
    ASSERT_GT(phones[k].end_s - phones[k].start_s, 1e-3) << k;
  }
  // Boundaries the errors moved are 30–80 ms from where they were: measured against the truth's
  // nearest boundary, the share within 20 ms is what evaluations of real aligners report.
  std::vector<double> truth_bounds;
  for (std::size_t k = 1; k < truth.size(); ++k) truth_bounds.push_back(truth[k].start_s);
  int within_20ms = 0;
  for (std::size_t k = 1; k < phones.size(); ++k) {
    const auto at = std::lower_bound(truth_bounds.begin(), truth_bounds.end(), phones[k].start_s);
    double nearest = 1e9;
    if (at != truth_bounds.end()) nearest = *at - phones[k].start_s;
    if (at != truth_bounds.begin()) nearest = std::min(nearest, phones[k].start_s - *(at - 1));
    within_20ms += nearest <= 0.020;
  }
  const double share = static_cast<double>(within_20ms) / (phones.size() - 1);
  std::printf("aligner errors: %d/%d boundaries misplaced, %d/%d short phones merged, %d/%d long split; %.1f %% of "
              "boundaries within 20 ms of a true one\n",
              counts.misplaced, counts.boundaries, counts.merged, counts.short_phones, counts.split, counts.long_phones,
              100 * share);
  EXPECT_GT(share, 0.85);
  EXPECT_LT(share, 0.95);
}

TEST(AlignerErrors, NoneChangesNothingAndDrawsNothing) {
  auto rng = test::Rng(32);
  std::vector<core::Interval> phones = ManyPhones(rng);
  const std::vector<core::Interval> before = phones;
  const std::mt19937_64 state = rng;
  const sim::AlignerErrorCounts counts = sim::ApplyAlignerErrors(phones, sim::AlignerErrorOptions::None(), rng);
  EXPECT_EQ(counts.merged + counts.split + counts.misplaced, 0);
  EXPECT_TRUE(rng == state);  // simple-actor sessions stay what they were
  ASSERT_EQ(phones.size(), before.size());
  for (std::size_t k = 0; k < phones.size(); ++k) EXPECT_EQ(phones[k].start_s, before[k].start_s);
  sim::AlignerErrorOptions bad;
  bad.merge_rate = 1.5;
  EXPECT_THROW(sim::ApplyAlignerErrors(phones, bad, rng), OptionsError);
  bad = {};
  bad.misplaced_max_s = 0.01;  // below misplaced_min_s
  EXPECT_THROW(bad.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::sim
