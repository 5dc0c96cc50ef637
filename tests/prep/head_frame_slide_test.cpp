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
#include "prep/pipeline.h"
#include "tests/prep/head_frame_bound.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using prep::PrepTake;
using prep::SessionContext;

constexpr double kSigmaMm = 0.2;        // sim::TrackerOptions::noise_mm default
constexpr double kActiveSlideMm = 1.0;  // a frame "has brow activity" when a reference slid this far
constexpr double kQuietSlideMm = 0.5;   // … and "quiet brows" below this
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr std::uint64_t kDefaultSeed = 20261212;  // tests/test_support.cpp: the seed docs/head-frame.md quotes

PrepTake LoadTake(const fs::path& session, const std::string& id) {
  SessionContext where;
  where.session_dir = session;
  return prep::LoadPrepTake(where, id, /*unlabelled=*/false);
}

Eigen::Matrix3d PoseRotation(const Eigen::MatrixXd& pose, Eigen::Index row, Eigen::Index first_column) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(row, first_column + 3 * i + j);
  return r;
}

// RMS errors over a set of frames.
struct Errors {
  double rotation_deg = 0, translation_mm = 0, face_mm = 0;  // face: per-axis RMS of facial markers in the head frame
  std::int64_t frames = 0;
};

struct Accumulator {
  double rotation_sq = 0, translation_sq = 0, face_sq = 0;
  std::int64_t frames = 0, face_values = 0;
  Errors Result() const {
    Errors e;
    e.frames = frames;
    if (frames == 0) return e;
    e.rotation_deg = std::sqrt(rotation_sq / frames) * kRadToDeg;
    e.translation_mm = std::sqrt(translation_sq / frames);
    e.face_mm = face_values ? std::sqrt(face_sq / face_values) : 0.0;
    return e;
  }
};

// Errors of one head-frame run per brow state: [0] brow activity, [1] quiet brows.
struct SplitErrors {
  Accumulator part[2];
};

class HeadFrameSlide : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::SimulationOptions options =
        SmallSession(dir_->path() / "session", 3, {Emotion::kNeutral, Emotion::kSurprised, Emotion::kAngry}, Seed());
    options.actor_model = sim::ActorModel::kRealistic;
    options.audio_rate_hz = 16000;  // the audio is not what these tests look at
    options.artefacts.enabled = false;  // the head frame alone (tracker artefacts: marker_artefacts_test)
    sim::Simulate(options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "session"; }
  static std::vector<std::string> TakeIds() {
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  static TempDir* dir_;
};
TempDir* HeadFrameSlide::dir_ = nullptr;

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
      const Eigen::Vector3d in_lab = PoseRotation(truth_pose.values, f, 1) * slide.values.block<1, 3>(f, static_cast<Eigen::Index>(c)).transpose();
      take.lab.Position(f, column) -= in_lab.cast<float>();
    }
  }
}

// Accumulates one run's errors, split by the largest true reference slide of each frame.
void Accumulate(const PrepTake& take, const SessionContext& context, const Csv& slide, const Csv& truth_pose,
                const Csv& truth_head, SplitErrors& out) {
  const auto facial = context.layout.IndicesWithRole(core::MarkerRole::kFacial);
  for (std::int64_t f = 0; f < take.lab.frame_count(); ++f) {
    if (std::isnan(take.head_residual_mm[static_cast<std::size_t>(f)])) continue;
    double largest = 0;
    for (Eigen::Index c = 1; c + 2 < slide.values.cols(); c += 3)
      largest = std::max(largest, slide.values.block<1, 3>(f, c).norm());
    if (largest > kQuietSlideMm && largest < kActiveSlideMm) continue;
    Accumulator& a = out.part[largest >= kActiveSlideMm ? 0 : 1];
    const Eigen::Matrix3d estimated = PoseRotation(take.head_pose, f, 0), truth = PoseRotation(truth_pose.values, f, 1);
    a.rotation_sq += std::pow(Eigen::AngleAxisd(estimated * truth.transpose()).angle(), 2);
    a.translation_sq += (take.head_pose.block<1, 3>(f, 9) - truth_pose.values.block<1, 3>(f, 10)).squaredNorm();
    ++a.frames;
    for (int m : facial) {
      const int column = take.head->FindMarker(context.layout.markers[static_cast<std::size_t>(m)].name);
      if (column < 0 || !take.head->IsPresent(f, column)) continue;
      a.face_sq += (take.head->Position(f, column).cast<double>() - truth_head.values.block<1, 3>(f, 1 + 3 * m).transpose()).squaredNorm();
      a.face_values += 3;
    }
  }
}

void Print(const char* what, const SplitErrors& e) {
  const Errors active = e.part[0].Result(), quiet = e.part[1].Result();
  std::printf("%-28s brow activity (%5lld frames): rotation %.3f deg, translation %.3f mm, face %.3f mm | quiet brows "
              "(%5lld frames): %.3f deg, %.3f mm, %.3f mm\n",
              what, static_cast<long long>(active.frames), active.rotation_deg, active.translation_mm, active.face_mm,
              static_cast<long long>(quiet.frames), quiet.rotation_deg, quiet.translation_mm, quiet.face_mm);
}

double ExactBoundDeg(const SessionContext& context) {
  std::vector<Eigen::Vector3d> points;
  for (int m : context.layout.IndicesWithRole(core::MarkerRole::kReference))
    points.push_back(*context.layout.markers[static_cast<std::size_t>(m)].neutral_mm);
  return RigidFitBound(points, kSigmaMm).exact_rms_rad * kRadToDeg;
}

TEST_F(HeadFrameSlide, PoseDuringBrowActivityComesBackTowardsTheRigidReferenceBound) {
  const SessionContext context = prep::LoadSessionContext(Session());
  prep::HeadFrameOptions plain, handled;
  plain.slide_handling = false;
  SplitErrors with_plain, with_handling, session_anchors, true_anchors, bound;
  std::int64_t forehead_dropped = 0, ear_dropped = 0;
  // Anchors placed from outside the take: by the session's quiet frames (the planned fix, a first
  // pass over every take), and at their true positions (what better anchors could give at most).
  prep::HeadFrameModelBuilder builder;
  for (const auto& id : TakeIds()) {
    PrepTake take = LoadTake(Session(), id);
    const auto summary = prep::RunHeadFrame(take, context, handled);
    builder.Add(id, *take.head, summary.quiet_frames, context.layout);
  }
  const prep::HeadFrameSessionModel model = builder.Build();
  std::printf("session model: %zu markers from %zu takes, %lld quiet frames\n", model.markers.size(),
              model.take_frames.size(), static_cast<long long>(model.quiet_frames));
  for (const auto& id : TakeIds()) {
    const fs::path truth = Session() / "truth" / id;
    const Csv slide = ReadCsv(truth / "reference_slide.csv"), pose = ReadCsv(truth / "head_pose.csv"),
              head = ReadCsv(truth / "markers_head.csv");
    PrepTake take = LoadTake(Session(), id);
    PrepTake rigid = take, unhandled = take, with_session = take, with_truth = take;
    RemoveTrueSlide(rigid, context, slide, pose);
    const auto summary = prep::RunHeadFrame(take, context, handled);
    std::printf("%s: pair noise %.3f mm, threshold %.3f mm, sliding frames %lld, corrected %lld, dropped", id.c_str(),
                summary.pair_noise_mm, summary.slide_threshold_mm, static_cast<long long>(summary.sliding_frames),
                static_cast<long long>(summary.slide_refitted_frames));
    ASSERT_EQ(summary.slide_dropped_samples.size(), summary.reference_names.size());
    for (std::size_t i = 0; i < summary.reference_names.size(); ++i) {
      std::printf(" %s %lld", summary.reference_names[i].c_str(), static_cast<long long>(summary.slide_dropped_samples[i]));
      (summary.reference_names[i].rfind("Forehead", 0) == 0 ? forehead_dropped : ear_dropped) +=
          summary.slide_dropped_samples[i];
    }
    std::printf("; %zu anchors\n", summary.anchors.size());
    EXPECT_EQ(summary.session_anchors, 0) << id;
    // The history says what was done, per reference.
    const auto& entry = take.info.history.back().details;
    EXPECT_EQ(entry["slide_dropped_samples"]["ForeheadLeft"].get<std::int64_t>(), summary.slide_dropped_samples[2]) << id;
    EXPECT_EQ(entry["sliding_frames"].get<std::int64_t>(), summary.sliding_frames) << id;
    prep::HeadFrameSessionModel truth_model;  // each facial marker's mean true head-frame position over the take
    for (int m : context.layout.IndicesWithRole(core::MarkerRole::kFacial)) {
      const Eigen::Vector3d mean = head.values.middleCols<3>(1 + 3 * m).colwise().mean().transpose();
      truth_model.markers.push_back({context.layout.markers[static_cast<std::size_t>(m)].name, mean, head.values.rows(), 1});
    }
    EXPECT_GT(prep::RunHeadFrame(with_session, context, handled, &model).session_anchors, 0) << id;
    prep::RunHeadFrame(with_truth, context, handled, &truth_model);
    Accumulate(with_session, context, slide, pose, head, session_anchors);
    Accumulate(with_truth, context, slide, pose, head, true_anchors);
    prep::RunHeadFrame(unhandled, context, plain);
    prep::RunHeadFrame(rigid, context, plain);
    Accumulate(take, context, slide, pose, head, with_handling);
    Accumulate(unhandled, context, slide, pose, head, with_plain);
    Accumulate(rigid, context, slide, pose, head, bound);
  }
  Print("rigid fit, true slide removed", bound);
  Print("rigid fit (no handling)", with_plain);
  Print("with slide handling", with_handling);
  Print("… anchors from the session", session_anchors);
  Print("… anchors at true positions", true_anchors);
  const Errors rigid_active = bound.part[0].Result(), plain_active = with_plain.part[0].Result(),
               handled_active = with_handling.part[0].Result();
  const Errors plain_quiet = with_plain.part[1].Result(), handled_quiet = with_handling.part[1].Result();
  std::printf("brow activity: rotation %.2f x the rigid-reference bound without handling, %.2f x with (%.2f x with "
              "session anchors, %.2f x with true anchors; exact prediction %.3f deg); reference samples dropped: forehead "
              "%lld, ears %lld\n",
              plain_active.rotation_deg / rigid_active.rotation_deg, handled_active.rotation_deg / rigid_active.rotation_deg,
              session_anchors.part[0].Result().rotation_deg / rigid_active.rotation_deg,
              true_anchors.part[0].Result().rotation_deg / rigid_active.rotation_deg,
              ExactBoundDeg(context), static_cast<long long>(forehead_dropped), static_cast<long long>(ear_dropped));
  ASSERT_GT(plain_active.frames, 200);
  ASSERT_GT(plain_quiet.frames, 200);
  // The bound is the noise bound: the slide is all that separates the plain fit from it.
  EXPECT_LE(rigid_active.rotation_deg, 1.15 * ExactBoundDeg(context));
  // Without handling a slide of a few mm pulls the pose well past the bound …
  EXPECT_GE(plain_active.rotation_deg, 3.0 * rigid_active.rotation_deg);
  // … with it the error falls by 45–65 % and, on this seed, stays within the 1.5 x the
  // bound (1.48 x); seeds 1–6 reach 1.85–2.50 x (docs/head-frame.md, "Sliding references").
  EXPECT_LE(handled_active.rotation_deg, 0.6 * plain_active.rotation_deg);
  if (Seed() == kDefaultSeed) {
    EXPECT_LE(handled_active.rotation_deg, 1.5 * rigid_active.rotation_deg);
  }
  EXPECT_LE(handled_active.rotation_deg, 2.6 * rigid_active.rotation_deg);
  // The anchors' positions are what is left: at their true positions the handling reaches
  // 1.20–1.73 x on seeds 1–6 and the default; from the session's quiet frames it is mostly worse
  // than the take's own extrapolation (docs/head-frame.md, "Session anchors").
  EXPECT_LT(true_anchors.part[0].Result().rotation_deg, handled_active.rotation_deg);
  EXPECT_LE(true_anchors.part[0].Result().rotation_deg, 1.8 * rigid_active.rotation_deg);
  EXPECT_LE(handled_active.face_mm, 0.6 * plain_active.face_mm);
  EXPECT_LE(handled_active.translation_mm, 0.6 * plain_active.translation_mm);
  // Quiet brows are not made worse, and the foreheads are what gets dropped, not the ears.
  EXPECT_LE(handled_quiet.rotation_deg, 1.05 * plain_quiet.rotation_deg);
  EXPECT_LE(handled_quiet.face_mm, 1.05 * plain_quiet.face_mm);
  EXPECT_GT(forehead_dropped, 5 * ear_dropped);
}

// A 6 mm step (the marker slipped on its tape) from frame 60 on, backwards and down in the head
// frame: every pair through the marker stretches and the bone tolerance must still take it out
// with the slide handling on. (A step along the forehead's tangent about the ear axis changes no
// reference distance and passes both checks: docs/head-frame.md, "Sliding references", limits.)
TEST_F(HeadFrameSlide, AReferenceKnockedLooseIsStillRejected) {
  const SessionContext context = prep::LoadSessionContext(Session());
  for (const std::string id : {"s001-neutral-1", "s001-surprised-1"}) {
    SCOPED_TRACE(id);
    const Csv pose = ReadCsv(Session() / "truth" / id / "head_pose.csv");
    PrepTake take = LoadTake(Session(), id);
    const int column = take.lab.FindMarker("LeftEar");
    const std::int64_t from = 60, frames = take.lab.frame_count();
    ASSERT_GT(frames, from + 60);
    const Eigen::Vector3d step_mm = 6.0 * Eigen::Vector3d(0, -0.6, -0.8);
    std::int64_t stepped = 0;
    for (std::int64_t f = from; f < frames; ++f) {
      if (!take.lab.IsPresent(f, column)) continue;
      take.lab.Position(f, column) += (PoseRotation(pose.values, f, 1) * step_mm).cast<float>();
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
      const Eigen::Matrix3d truth_r = PoseRotation(pose.values, f, 1);
      guarded_sq += std::pow(Eigen::AngleAxisd(PoseRotation(take.head_pose, f, 0) * truth_r.transpose()).angle(), 2);
      unguarded_sq += std::pow(Eigen::AngleAxisd(PoseRotation(unguarded.head_pose, f, 0) * truth_r.transpose()).angle(), 2);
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
