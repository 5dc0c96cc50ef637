// The head frame on the realistic actor, whose forehead references slide with the brows (up to
// ~4 mm) and whose ear references move a little with the jaw (sim/skin_slide.h): head-pose and
// head-frame marker error against the simulator's truth, during brow activity and with quiet
// brows, with and without the slide handling, against the bound of a fit whose references stayed
// rigid (the same take with the true slide taken out of the references); a reference knocked
// loose is still rejected. docs/head-frame.md quotes the printed figures.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "prep/head_frame.h"
#include "prep/head_frame_session_gains.h"
#include "prep/pipeline.h"
#include "tests/prep/head_frame_bound.h"
#include "tests/prep/head_pose_error.h"
#include "tests/prep/slide_session.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using prep::PrepTake;
using prep::SessionContext;

constexpr double kSigmaMm = 0.2;        // sim::TrackerOptions::noise_mm default
constexpr double kActiveSlideMm = 1.0;  // a frame "has brow activity" when a reference slid this far
constexpr double kQuietSlideMm = 0.5;   // … and "quiet brows" below this
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr std::uint64_t kDefaultSeed = 20261212;  // tests/test_support.cpp: the seed docs/head-frame.md quotes

// Errors of one head-frame run per brow state: [0] brow activity, [1] quiet brows.
struct SplitErrors {
  HeadPoseErrors part[2];
};

class HeadFrameSlide : public SlideSessionSuite {
 protected:
  static std::vector<std::string> TakeIds() { return SortedTakeIds(Session()); }
};

// The take with the true skin slide taken out of its reference markers: what a fit on references
// that stayed rigid would see (same noise, same gaps).
void RemoveTrueSlide(PrepTake& take, const SessionContext& context, const Csv& slide, const Csv& truth_pose) {
  for (std::size_t c = 1; c + 2 < slide.header.size(); c += 3) {
    const std::string name = slide.header[c].substr(0, slide.header[c].size() - 3);  // "<name>_dx"
    const int column = take.lab.FindMarker(name);
    ASSERT_GE(column, 0) << name;
    ASSERT_GE(context.layout.Find(name), 0) << name;
    for (std::int64_t f = 0; f < take.lab.frame_count(); ++f) {
      if (!take.lab.IsPresent(f, column)) continue;
      const Eigen::Vector3d in_lab = PoseRotationAt(truth_pose.values, f, 1) * slide.values.block<1, 3>(f, static_cast<Eigen::Index>(c)).transpose();
      take.lab.Position(f, column) -= in_lab.cast<float>();
    }
  }
}

// Accumulates one run's errors, split by the largest true reference slide of each frame.
void Accumulate(const PrepTake& take, const SessionContext& context, const Csv& slide, const Csv& truth_pose,
                const Csv& truth_head, SplitErrors& out) {
  for (std::int64_t f = 0; f < take.lab.frame_count(); ++f) {
    if (std::isnan(take.head_residual_mm[static_cast<std::size_t>(f)])) continue;
    double largest = 0;
    for (Eigen::Index c = 1; c + 2 < slide.values.cols(); c += 3)
      largest = std::max(largest, slide.values.block<1, 3>(f, c).norm());
    if (largest > kQuietSlideMm && largest < kActiveSlideMm) continue;
    out.part[largest >= kActiveSlideMm ? 0 : 1].Add(take, context, truth_pose, truth_head, f);
  }
}

void Print(const char* what, const SplitErrors& e) {
  const HeadPoseErrors &active = e.part[0], &quiet = e.part[1];
  std::printf("%-32s brow activity (%5lld frames): rotation %.3f deg, translation %.3f mm, face %.3f mm | quiet brows "
              "(%5lld frames): %.3f deg, %.3f mm, %.3f mm\n",
              what, static_cast<long long>(active.poses), active.RotationDeg(), active.TranslationMm(), active.FaceMm(),
              static_cast<long long>(quiet.poses), quiet.RotationDeg(), quiet.TranslationMm(), quiet.FaceMm());
}

double ExactBoundDeg(const SessionContext& context) {
  std::vector<Eigen::Vector3d> points;
  for (int m : context.layout.IndicesWithRole(core::MarkerRole::kReference))
    points.push_back(*context.layout.markers[static_cast<std::size_t>(m)].neutral_mm);
  return RigidFitBound(points, kSigmaMm).exact_rms_rad * kRadToDeg;
}

// One session's head-frame runs against truth.
struct Measured {
  SplitErrors bound;          // rigid fit on references with the true slide taken out
  SplitErrors plain;          // rigid fit, no handling
  SplitErrors refits;         // the refits of sliding frames alone (slide_model off)
  SplitErrors refits_session_anchors, refits_true_anchors;  // … with anchors from outside the take (the record)
  SplitErrors model;          // the slide model, gains fitted per take (--no-session-slide-gains)
  SplitErrors model_session;  // the slide model, gains pooled over the session's takes (prep's default)
  std::int64_t forehead_dropped = 0, ear_dropped = 0, modelled_takes = 0;
  std::int64_t brows_left_out = 0;  // samples of brow anchors left out where they moved with the rise
  double exact_bound_deg = 0;
  double Ratio(const SplitErrors& e) const { return e.part[0].RotationDeg() / bound.part[0].RotationDeg(); }
};

// `everything`: also the refits with anchors from the session and at their true positions.
Measured Measure(const fs::path& session, bool everything) {
  const SessionContext context = prep::LoadSessionContext(session);
  Measured out;
  out.exact_bound_deg = ExactBoundDeg(context);
  prep::HeadFrameOptions plain, refits, model;
  plain.slide_handling = false;
  refits.slide_model = false;
  // A first pass over every take learns what is learned over the session: the anchors' positions
  // from the quiet frames (the refits' record) and the slide model's gains.
  prep::HeadFrameModelBuilder anchor_builder, gain_builder;
  for (const auto& id : SortedTakeIds(session)) {
    PrepTake take = LoadSessionTake(session, id), refitted = take;
    const auto summary = prep::RunHeadFrame(take, context, model);
    EXPECT_TRUE(prep::AddSlideGainRecord(gain_builder, prep::SlideGainRecord(summary))) << id;  // as RunPrep pools them
    if (everything) {
      const auto refit_summary = prep::RunHeadFrame(refitted, context, refits);
      anchor_builder.Add(id, *refitted.head, refit_summary.quiet_frames, context.layout);
    }
  }
  const prep::HeadFrameSessionModel anchors = anchor_builder.Build(), gains = gain_builder.Build();
  for (const auto& [name, g] : gains.slide_gains)
    std::printf("session gains %-13s (rows x, y, z; columns raise, lower, squeeze): [%.2f %.2f %.2f] [%.2f %.2f %.2f] "
                "[%.2f %.2f %.2f]\n", name.c_str(), g(0, 0), g(0, 1), g(0, 2), g(1, 0), g(1, 1), g(1, 2), g(2, 0), g(2, 1), g(2, 2));
  for (const auto& id : SortedTakeIds(session)) {
    const fs::path truth = session / "truth" / id;
    const Csv slide = ReadCsv(truth / "reference_slide.csv"), pose = ReadCsv(truth / "head_pose.csv"),
              head = ReadCsv(truth / "markers_head.csv");
    PrepTake take = LoadSessionTake(session, id);
    PrepTake rigid = take, unhandled = take, refitted = take, with_gains = take;
    RemoveTrueSlide(rigid, context, slide, pose);
    const auto summary = prep::RunHeadFrame(take, context, model);
    std::printf("%s: pair noise %.3f mm, sliding frames %lld, refitted %lld, slide model on %lld frames", id.c_str(),
                summary.pair_noise_mm, static_cast<long long>(summary.sliding_frames),
                static_cast<long long>(summary.slide_refitted_frames), static_cast<long long>(summary.slide_model_frames));
    for (std::size_t i = 0; i < summary.slide_model_gains.size(); ++i)
      if (!summary.slide_model_drivers[i].empty())
        std::printf(", %s raise %.2f lower %.2f (slide RMS %.2f mm)", summary.reference_names[i].c_str(),
                    summary.slide_model_gains[i](1, 0), summary.slide_model_gains[i](1, 1), summary.slide_model_rms_mm[i]);
    std::printf("\n");
    out.modelled_takes += summary.slide_model_frames > 0 ? 1 : 0;
    // The history says what was done.
    const auto& entry = take.info.history.back().details;
    EXPECT_EQ(entry["slide_model_frames"].get<std::int64_t>(), summary.slide_model_frames) << id;
    EXPECT_EQ(entry["sliding_frames"].get<std::int64_t>(), summary.sliding_frames) << id;
    if (summary.slide_model_frames > 0) {
      EXPECT_TRUE(entry["slide_model_fit"].contains("ForeheadLeft")) << id;
      EXPECT_FALSE(entry["slide_model_session_gains"].get<bool>()) << id;
      // Anchors that moved with the brows are recorded with what was left out of them.
      EXPECT_EQ(entry["slide_model_coupled_anchors"].size(), summary.slide_model_coupled_anchors.size()) << id;
      for (const auto& coupled : summary.slide_model_coupled_anchors) {
        EXPECT_EQ(entry["slide_model_coupled_anchors"][coupled.name]["left_out_samples"].get<std::int64_t>(), coupled.left_out);
        if (coupled.name.rfind("Brow", 0) == 0) out.brows_left_out += coupled.left_out;
      }
    }
    const auto refit_summary = prep::RunHeadFrame(refitted, context, refits);
    EXPECT_EQ(refit_summary.slide_model_frames, 0) << id;
    for (std::size_t i = 0; i < refit_summary.reference_names.size(); ++i)
      (refit_summary.reference_names[i].rfind("Forehead", 0) == 0 ? out.forehead_dropped : out.ear_dropped) +=
          refit_summary.slide_dropped_samples[i];
    EXPECT_EQ(prep::RunHeadFrame(with_gains, context, model, &gains).slide_model_session_gains, summary.slide_model_frames > 0)
        << id;
    prep::RunHeadFrame(unhandled, context, plain);
    prep::RunHeadFrame(rigid, context, plain);
    Accumulate(rigid, context, slide, pose, head, out.bound);
    Accumulate(unhandled, context, slide, pose, head, out.plain);
    Accumulate(refitted, context, slide, pose, head, out.refits);
    Accumulate(take, context, slide, pose, head, out.model);
    Accumulate(with_gains, context, slide, pose, head, out.model_session);
    if (everything) {
      PrepTake with_session = LoadSessionTake(session, id), with_truth = with_session;
      prep::HeadFrameSessionModel truth_model;  // each facial marker's mean true head-frame position over the take
      for (int m : context.layout.IndicesWithRole(core::MarkerRole::kFacial)) {
        const Eigen::Vector3d mean = head.values.middleCols<3>(1 + 3 * m).colwise().mean().transpose();
        truth_model.markers.push_back({context.layout.markers[static_cast<std::size_t>(m)].name, mean, head.values.rows(), 1});
      }
      const auto anchored = prep::RunHeadFrame(with_session, context, refits, &anchors);
      if (anchored.sliding_frames > 0) {  // a take with nothing to refit uses no anchors
        EXPECT_GT(anchored.session_anchors, 0) << id;
      }
      prep::RunHeadFrame(with_truth, context, refits, &truth_model);
      Accumulate(with_session, context, slide, pose, head, out.refits_session_anchors);
      Accumulate(with_truth, context, slide, pose, head, out.refits_true_anchors);
    }
  }
  Print("rigid fit, true slide removed", out.bound);
  Print("rigid fit (no handling)", out.plain);
  Print("refits of sliding frames", out.refits);
  if (everything) {
    Print("… anchors from the session", out.refits_session_anchors);
    Print("… anchors at true positions", out.refits_true_anchors);
  }
  Print("slide model, gains per take", out.model);
  Print("slide model, session gains", out.model_session);
  std::printf("brow activity, rotation x the rigid-reference bound (%.3f deg; exact prediction %.3f deg): plain %.2f, "
              "refits %.2f, slide model %.2f, with session gains %.2f",
              out.bound.part[0].RotationDeg(), out.exact_bound_deg, out.Ratio(out.plain), out.Ratio(out.refits),
              out.Ratio(out.model), out.Ratio(out.model_session));
  if (everything)
    std::printf("; refits with session anchors %.2f, with true anchors %.2f", out.Ratio(out.refits_session_anchors),
                out.Ratio(out.refits_true_anchors));
  std::printf("; brow anchor samples left out %lld\n", static_cast<long long>(out.brows_left_out));
  return out;
}

// What holds on every seed measured (docs/head-frame.md, "Slide model"); the limits on the
// rotation during brow activity, as multiples of the rigid-reference bound, are per seed.
void ExpectSlideModelHolds(const Measured& m, double per_take_limit, double session_limit) {
  const HeadPoseErrors &bound = m.bound.part[0], &plain = m.plain.part[0], &model = m.model.part[0],
                       &session = m.model_session.part[0];
  ASSERT_GT(plain.poses, 200);
  ASSERT_GT(m.plain.part[1].poses, 200);
  ASSERT_GT(m.modelled_takes, 2);
  // The brows pass the refits' stillness test; where they rose with the skin they are no anchors.
  EXPECT_GT(m.brows_left_out, 100);
  // The bound is the noise bound: the slide is all that separates the plain fit from it.
  EXPECT_LE(bound.RotationDeg(), 1.15 * m.exact_bound_deg);
  // Without handling a slide of a few mm pulls the pose well past the bound …
  EXPECT_GE(plain.RotationDeg(), 3.0 * bound.RotationDeg());
  // … with the slide model it comes back towards the bound: on the seeds ctest runs within the
  // issue's 1.5 x with the session's gains (1.12–1.22 x), per take 1.19–1.21 x; all of seeds 1–6
  // and the default meet 1.5 x with the session's gains (0.93–1.22 x; with 10 sentences per
  // emotion 0.88–1.37 x) and per take (0.92–1.29 x; 0.99–1.51 x) (docs/head-frame.md). The
  // session's gains beat the refits on every seed.
  EXPECT_LE(model.RotationDeg(), per_take_limit * bound.RotationDeg());
  EXPECT_LE(session.RotationDeg(), session_limit * bound.RotationDeg());
  EXPECT_LT(session.RotationDeg(), m.refits.part[0].RotationDeg());
  EXPECT_LE(model.RotationDeg(), 0.5 * plain.RotationDeg());
  EXPECT_LE(model.FaceMm(), 0.6 * plain.FaceMm());
  EXPECT_LE(model.TranslationMm(), 0.6 * plain.TranslationMm());
  // Quiet brows are not made worse than by the plain fit or the refits.
  for (const SplitErrors* other : {&m.plain, &m.refits}) {
    EXPECT_LE(m.model.part[1].RotationDeg(), 1.05 * other->part[1].RotationDeg());
    EXPECT_LE(m.model.part[1].FaceMm(), 1.05 * other->part[1].FaceMm());
  }
}

TEST_F(HeadFrameSlide, PoseDuringBrowActivityComesBackToTheRigidReferenceBound) {
  const Measured m = Measure(Session(), /*everything=*/true);
  // Replaying another seed (FACECAP_TEST_SEED) checks the goal with the session's gains and the
  // worst measured per take (1.51 x: seed 3 with 10 sentences per emotion).
  const bool default_seed = Seed() == kDefaultSeed;
  ExpectSlideModelHolds(m, default_seed ? 1.5 : 1.6, 1.5);
  // The record (docs/head-frame.md): the refits alone removed 45–65 % of the plain fit's error,
  // the foreheads are what they left out, and anchors at their true positions did better than the
  // take's own.
  EXPECT_LE(m.refits.part[0].RotationDeg(), 0.6 * m.plain.part[0].RotationDeg());
  EXPECT_GT(m.forehead_dropped, 5 * m.ear_dropped);
  EXPECT_LT(m.refits_true_anchors.part[0].RotationDeg(), m.refits.part[0].RotationDeg());
}

// Two more seeds, each with its own session (the default seed's is the fixture's): seed 2 at
// 1.19 x per take and 1.12 x with the session's gains, seed 6 at 1.21 x and 1.21 x.
struct SeedLimits {
  std::uint64_t seed;
  double per_take_limit, session_limit;
};
class HeadFrameSlideSeeds : public ::testing::TestWithParam<SeedLimits> {};

TEST_P(HeadFrameSlideSeeds, PoseDuringBrowActivityComesBackToTheRigidReferenceBound) {
  TempDir dir;
  SimulateSlideSession(dir.path() / "session", GetParam().seed);
  ExpectSlideModelHolds(Measure(dir.path() / "session", /*everything=*/false), GetParam().per_take_limit,
                        GetParam().session_limit);
}

INSTANTIATE_TEST_SUITE_P(Seeds, HeadFrameSlideSeeds,
                         ::testing::Values(SeedLimits{2, 1.5, 1.5}, SeedLimits{6, 1.5, 1.5}),
                         [](const ::testing::TestParamInfo<SeedLimits>& param_info) { return "seed" + std::to_string(param_info.param.seed); });

// A 6 mm step (the marker slipped on its tape) from frame 60 on, backwards and down in the head
// frame: every pair through the marker stretches and the bone tolerance must still take it out
// with the slide handling on. (A step along the forehead's tangent about the ear axis changes no
// reference distance and passes both checks: docs/head-frame.md, "Sliding references", limits.)
TEST_F(HeadFrameSlide, AReferenceKnockedLooseIsStillRejected) {
  const SessionContext context = prep::LoadSessionContext(Session());
  for (const std::string id : {"s001-neutral-1", "s001-surprised-1"}) {
    SCOPED_TRACE(id);
    const Csv pose = ReadCsv(Session() / "truth" / id / "head_pose.csv");
    PrepTake take = LoadSessionTake(Session(), id);
    const int column = take.lab.FindMarker("LeftEar");
    const std::int64_t from = 60, frames = take.lab.frame_count();
    ASSERT_GT(frames, from + 60);
    const Eigen::Vector3d step_mm = 6.0 * Eigen::Vector3d(0, -0.6, -0.8);
    std::int64_t stepped = 0;
    for (std::int64_t f = from; f < frames; ++f) {
      if (!take.lab.IsPresent(f, column)) continue;
      take.lab.Position(f, column) += (PoseRotationAt(pose.values, f, 1) * step_mm).cast<float>();
      ++stepped;
    }
    ASSERT_GT(stepped, 50);
    PrepTake unguarded = take;
    const auto summary = prep::RunHeadFrame(take, context, {});
    prep::HeadFrameOptions off;
    off.bone_tolerance_mm = 1e6;
    off.slide_handling = false;
    prep::RunHeadFrame(unguarded, context, off);
    std::int64_t flagged = 0;
    for (std::int64_t f = from; f < frames; ++f)
      if (take.lab.IsPresent(f, column) && (take.head->flags(f, column) & core::kInvalid)) ++flagged;
    double guarded_sq = 0, unguarded_sq = 0;
    int poses = 0;
    for (std::int64_t f = from + 10; f < frames; ++f) {
      if (std::isnan(take.head_pose(f, 0)) || std::isnan(unguarded.head_pose(f, 0))) continue;
      const Eigen::Matrix3d truth_r = PoseRotationAt(pose.values, f, 1);
      guarded_sq += std::pow(Eigen::AngleAxisd(PoseRotationAt(take.head_pose, f, 0) * truth_r.transpose()).angle(), 2);
      unguarded_sq += std::pow(Eigen::AngleAxisd(PoseRotationAt(unguarded.head_pose, f, 0) * truth_r.transpose()).angle(), 2);
      ++poses;
    }
    ASSERT_GT(poses, 40);
    const double guarded = std::sqrt(guarded_sq / poses) * kRadToDeg, unguarded_deg = std::sqrt(unguarded_sq / poses) * kRadToDeg;
    std::printf("knocked-loose ear (%s): %lld of %lld stepped samples rejected by the bone tolerance; rotation RMS "
                "%.3f deg, %.3f deg with neither check\n",
                id.c_str(), static_cast<long long>(flagged), static_cast<long long>(stepped), guarded, unguarded_deg);
    EXPECT_EQ(flagged, stepped);
    EXPECT_EQ(summary.rejected_reference_samples, stepped);
    // Three references remain, two of them sliding foreheads: the loss of an ear costs accuracy the
    // anchors do not win back yet (docs/head-frame.md, limits), but the step no longer adds to it.
    EXPECT_LT(guarded, unguarded_deg);
  }
}

TEST(HeadFrameSlideOptions, CheckNamesTheField) {
  prep::HeadFrameOptions options;
  options.slide_threshold = 0;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("slide_threshold = 0"), std::string::npos) << error.what();
  }
  options = {};
  options.slide_window_s = 3;
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.slide_smoothing_s = -1;
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.anchor_max_spread_mm = std::nan("");
  EXPECT_THROW(options.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::test
