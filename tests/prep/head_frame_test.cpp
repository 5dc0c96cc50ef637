// The head frame stage against the simulator's truth: pose error at the noise bound, head-frame
// markers at the lips, invalid frames kept and flagged, a displaced reference rejected, clear
// errors for unusable layouts, and paper-scale speed.
#include "prep/head_frame.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/mpeg4/fapu.h"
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

constexpr double kSigmaMm = 0.2;  // sim::TrackerOptions::noise_mm default

// The pipeline's own loader, so the test reads the session exactly as prep does.
SessionContext LoadContext(const fs::path& session) { return prep::LoadSessionContext(session); }

PrepTake LoadTake(const fs::path& session, const std::string& id) {
  SessionContext where;  // LoadPrepTake only needs the session folder
  where.session_dir = session;
  return prep::LoadPrepTake(where, id, /*unlabelled=*/false);
}

Eigen::Matrix3d PoseRotation(const Eigen::MatrixXd& pose, Eigen::Index row, Eigen::Index first_column) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(row, first_column + 3 * i + j);
  return r;
}

class HeadFrameSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::Simulate(SmallSession(dir_->path() / "session", 2, {Emotion::kHappy, Emotion::kAngry}, Seed()));
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "session"; }
  static std::vector<std::string> TakeIds() {
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  // The reference markers' RMS radius about their centroid and the exact small-noise prediction
  // of the RMS rotation angle, σ·sqrt(trace(J⁻¹)), J = Σ(|p|²I − ppᵀ) over centred references.
  // `skip`: a layout index left out (a reference missing or rejected), -1 for none.
  static void ReferenceGeometry(const core::MarkerLayout& layout, double& r, double& exact_rms_rad, int& n,
                                int skip = -1) {
    std::vector<Eigen::Vector3d> points;
    for (int m : layout.IndicesWithRole(core::MarkerRole::kReference))
      if (m != skip) points.push_back(*layout.markers[static_cast<std::size_t>(m)].neutral_mm);
    const ReferenceBound bound = RigidFitBound(points, kSigmaMm);
    n = bound.count;
    r = bound.rms_radius_mm;
    exact_rms_rad = bound.exact_rms_rad;
  }
  static TempDir* dir_;
};
TempDir* HeadFrameSession::dir_ = nullptr;

TEST_F(HeadFrameSession, PoseAndHeadMarkersMatchTruthWithinNoise) {
  const SessionContext context = LoadContext(Session());
  double r = 0, exact = 0;
  int n = 0;
  ReferenceGeometry(context.layout, r, exact, n);
  // FACTS.md §5: per-axis rotation error σ / (r·√(2n/3)); the angle of R_est·R_trueᵀ sums three
  // axes, so its RMS is √3 times that for an isotropic configuration.
  const double bound = kSigmaMm / (r * std::sqrt(2.0 * n / 3.0));

  double angle_sq = 0, translation_sq = 0, lip_sq = 0, angles_sq = 0;
  std::int64_t pose_count = 0, lip_count = 0;
  for (const auto& id : TakeIds()) {
    PrepTake take = LoadTake(Session(), id);
    const auto summary = prep::RunHeadFrame(take, context, {});
    EXPECT_EQ(summary.frames, take.lab.frame_count());
    EXPECT_EQ(summary.rejected_reference_samples, 0) << id;
    // Rigid references: the slide handling finds (next to) nothing to correct — a noise excursion
    // past 4 σ of the smoothed pair distances now and then (2 frames of seed 4) — so these figures
    // are the plain fit's.
    EXPECT_LE(summary.slide_refitted_frames, summary.frames / 50) << id;
    EXPECT_GT(summary.median_residual_mm, 0.5 * kSigmaMm);
    EXPECT_LT(summary.median_residual_mm, 2.0 * kSigmaMm);
    ASSERT_TRUE(take.head);
    ASSERT_EQ(take.head->frame_count(), take.lab.frame_count());
    EXPECT_EQ(take.info.history.back().name, "head");

    const Csv truth_pose = ReadCsv(Session() / "truth" / id / "head_pose.csv");
    const Csv truth_head = ReadCsv(Session() / "truth" / id / "markers_head.csv");
    ASSERT_EQ(truth_pose.values.rows(), take.lab.frame_count());
    for (std::int64_t f = 0; f < take.lab.frame_count(); ++f) {
      ASSERT_EQ(truth_pose.values(f, 0), static_cast<double>(take.lab.first_frame + f));
      if (std::isnan(take.head_residual_mm[static_cast<std::size_t>(f)])) continue;  // dropped frame
      const Eigen::Matrix3d estimated = PoseRotation(take.head_pose, f, 0), truth = PoseRotation(truth_pose.values, f, 1);
      angle_sq += std::pow(Eigen::AngleAxisd(estimated * truth.transpose()).angle(), 2);
      translation_sq += (take.head_pose.block<1, 3>(f, 9) - truth_pose.values.block<1, 3>(f, 10)).squaredNorm();
      // Angles relative to the median pose, checked against the truth decomposed the same way.
      const Eigen::Vector3d truth_angles = prep::HeadAnglesFromRotation(summary.median_rotation.transpose() * truth);
      angles_sq += (take.head_angles.row(f).transpose() - truth_angles).squaredNorm();
      ++pose_count;
      for (int fp = 1; fp <= 8; ++fp) {
        const int m = context.layout.FindFeaturePoint("8." + std::to_string(fp));
        const int column = take.head->FindMarker(context.layout.markers[static_cast<std::size_t>(m)].name);
        if (!take.head->IsPresent(f, column)) continue;
        const Eigen::Vector3d truth_point = truth_head.values.block<1, 3>(f, 1 + 3 * m).transpose();
        lip_sq += (take.head->Position(f, column).cast<double>() - truth_point).squaredNorm();
        lip_count += 3;
      }
    }
  }
  ASSERT_GT(pose_count, 500);
  const double angle_rms = std::sqrt(angle_sq / pose_count);
  const double per_axis_rms = angle_rms / std::sqrt(3.0);
  const double lip_rms = std::sqrt(lip_sq / lip_count);
  std::printf("rotation: per-axis RMS %.4f deg, bound %.4f deg (ratio %.2f); angle RMS %.4f deg, exact prediction "
              "%.4f deg (ratio %.2f); r = %.1f mm\n",
              per_axis_rms * 180 / M_PI, bound * 180 / M_PI, per_axis_rms / bound, angle_rms * 180 / M_PI,
              exact * 180 / M_PI, angle_rms / exact, r);
  std::printf("translation RMS %.3f mm; lip marker per-axis RMS %.3f mm (sigma %.2f); angle RMS %.4f deg\n",
              std::sqrt(translation_sq / pose_count), lip_rms, kSigmaMm,
              std::sqrt(angles_sq / (3.0 * pose_count)) * 180 / M_PI);
  EXPECT_LE(per_axis_rms, 1.5 * bound);
  EXPECT_LE(angle_rms, 1.25 * exact);
  EXPECT_LE(std::sqrt(translation_sq / pose_count), 0.5);
  EXPECT_LE(lip_rms, 2.0 * kSigmaMm);
  EXPECT_LE(std::sqrt(angles_sq / (3.0 * pose_count)), 1.5 * exact);
}

TEST_F(HeadFrameSession, FramesWithTooFewReferencesAreFlaggedNotDropped) {
  const SessionContext context = LoadContext(Session());
  PrepTake take = LoadTake(Session(), TakeIds().front());
  const auto refs = context.layout.IndicesWithRole(core::MarkerRole::kReference);
  const int a = take.lab.FindMarker(context.layout.markers[static_cast<std::size_t>(refs[0])].name);
  const int b = take.lab.FindMarker(context.layout.markers[static_cast<std::size_t>(refs[2])].name);
  for (std::int64_t f = 10; f < 20; ++f) {  // two of four left: invalid
    take.lab.SetMissing(f, a);
    take.lab.SetMissing(f, b);
  }
  for (std::int64_t f = 30; f < 40; ++f) take.lab.SetMissing(f, a);  // three left: still a pose
  const std::int64_t frames = take.lab.frame_count();
  const auto summary = prep::RunHeadFrame(take, context, {});
  EXPECT_EQ(take.head->frame_count(), frames);
  EXPECT_GE(summary.invalid_frames, 10);
  const Csv truth_pose = ReadCsv(Session() / "truth" / take.id / "head_pose.csv");
  for (std::int64_t f = 10; f < 20; ++f) {
    for (int m = 0; m < take.head->marker_count(); ++m) {
      EXPECT_TRUE(take.head->flags(f, m) & core::kInvalid) << f << " " << m;
      EXPECT_FALSE(take.head->IsPresent(f, m));
    }
    EXPECT_TRUE(std::isnan(take.head_pose(f, 0)));
    EXPECT_TRUE(std::isnan(take.head_angles(f, 0)));
    EXPECT_TRUE(std::isnan(take.head_residual_mm[static_cast<std::size_t>(f)]));
  }
  double r = 0, exact = 0, angle_sq = 0;
  int n = 0;
  ReferenceGeometry(context.layout, r, exact, n, refs[0]);
  for (std::int64_t f = 30; f < 40; ++f) {
    ASSERT_FALSE(std::isnan(take.head_pose(f, 0))) << f;
    angle_sq += std::pow(Eigen::AngleAxisd(PoseRotation(take.head_pose, f, 0) * PoseRotation(truth_pose.values, f, 1).transpose()).angle(), 2);
    EXPECT_FALSE(take.head->flags(f, 5) & core::kInvalid);
  }
  // Three references: a weaker fit, but still at its own noise prediction (10 frames: loose factor).
  EXPECT_LE(std::sqrt(angle_sq / 10), 2.0 * exact);
}

TEST_F(HeadFrameSession, DisplacedReferenceIsRejectedByTheBoneTolerance) {
  const SessionContext context = LoadContext(Session());
  PrepTake take = LoadTake(Session(), TakeIds().back());
  const auto refs = context.layout.IndicesWithRole(core::MarkerRole::kReference);
  std::vector<int> columns;
  for (int m : refs) columns.push_back(take.lab.FindMarker(context.layout.markers[static_cast<std::size_t>(m)].name));
  const int bad = columns[2];
  PrepTake unguarded = take;
  int displaced = 0;
  for (std::int64_t f = 50; f < 100; ++f) {
    // 10 mm away from the other references' centroid, so every pair through it stretches.
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    int count = 0;
    for (int c : columns)
      if (c != bad && take.lab.IsPresent(f, c)) centroid += take.lab.Position(f, c), ++count;
    if (count < 3 || !take.lab.IsPresent(f, bad)) continue;
    centroid /= static_cast<float>(count);
    const Eigen::Vector3f shift = 10.0f * (take.lab.Position(f, bad) - centroid).normalized();
    take.lab.Position(f, bad) += shift;
    unguarded.lab.Position(f, bad) += shift;
    ++displaced;
  }
  ASSERT_GT(displaced, 40);
  const auto summary = prep::RunHeadFrame(take, context, {});
  EXPECT_EQ(summary.rejected_reference_samples, displaced);
  prep::HeadFrameOptions loose;
  loose.bone_tolerance_mm = 1e6;
  loose.slide_handling = false;  // it would catch the displacement too (head_frame_slide_test)
  prep::RunHeadFrame(unguarded, context, loose);

  const Csv truth_pose = ReadCsv(Session() / "truth" / take.id / "head_pose.csv");
  const Csv truth_head = ReadCsv(Session() / "truth" / take.id / "markers_head.csv");
  const int lip = context.layout.FindFeaturePoint("8.1");
  const int lip_column = take.head->FindMarker(context.layout.markers[static_cast<std::size_t>(lip)].name);
  double angle_sq = 0, lip_guarded_sq = 0, lip_unguarded_sq = 0;
  int poses = 0, lips = 0;
  for (std::int64_t f = 50; f < 100; ++f) {
    if (std::isnan(take.head_pose(f, 0))) continue;
    const Eigen::Matrix3d truth = PoseRotation(truth_pose.values, f, 1);
    angle_sq += std::pow(Eigen::AngleAxisd(PoseRotation(take.head_pose, f, 0) * truth.transpose()).angle(), 2);
    ++poses;
    if (take.lab.IsPresent(f, bad)) {
      EXPECT_TRUE(take.head->flags(f, bad) & core::kInvalid) << f;
    }
    if (!take.head->IsPresent(f, lip_column)) continue;
    const Eigen::Vector3d truth_lip = truth_head.values.block<1, 3>(f, 1 + 3 * lip).transpose();
    lip_guarded_sq += (take.head->Position(f, lip_column).cast<double>() - truth_lip).squaredNorm();
    lip_unguarded_sq += (unguarded.head->Position(f, lip_column).cast<double>() - truth_lip).squaredNorm();
    ++lips;
  }
  ASSERT_GT(lips, 20);
  double r = 0, exact = 0;
  int n = 0;
  ReferenceGeometry(context.layout, r, exact, n, refs[2]);
  const double guarded = std::sqrt(lip_guarded_sq / (3.0 * lips)), unguarded_rms = std::sqrt(lip_unguarded_sq / (3.0 * lips));
  std::printf("displaced reference: rotation RMS %.3f deg (3-reference prediction %.3f); upper-lip per-axis RMS "
              "%.3f mm with bone tolerance, %.3f mm without\n",
              std::sqrt(angle_sq / poses) * 180 / M_PI, exact * 180 / M_PI, guarded, unguarded_rms);
  EXPECT_LE(std::sqrt(angle_sq / poses), 1.5 * exact);
  EXPECT_LE(guarded, 2.5 * kSigmaMm);
  EXPECT_GT(unguarded_rms, 1.0);  // the displacement matters when it is not rejected
}

TEST_F(HeadFrameSession, TooFewReferenceMarkersInTheLayoutNameTakeAndStage) {
  SessionContext context = LoadContext(Session());
  PrepTake take = LoadTake(Session(), TakeIds().front());
  const auto refs = context.layout.IndicesWithRole(core::MarkerRole::kReference);
  context.layout.markers[static_cast<std::size_t>(refs[2])].role = core::MarkerRole::kOther;
  context.layout.markers[static_cast<std::size_t>(refs[3])].role = core::MarkerRole::kOther;
  try {
    prep::RunHeadFrame(take, context, {});
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("take " + take.id + ", head frame"), std::string::npos) << message;
    EXPECT_NE(message.find("only 2 reference markers"), std::string::npos) << message;
    EXPECT_NE(message.find("at least 3"), std::string::npos) << message;
  }
  EXPECT_FALSE(take.head);
}

TEST_F(HeadFrameSession, NoValidFrameIsAnError) {
  const SessionContext context = LoadContext(Session());
  PrepTake take = LoadTake(Session(), TakeIds().front());
  const int ear = take.lab.FindMarker("LeftEar"), other = take.lab.FindMarker("RightEar");
  for (std::int64_t f = 0; f < take.lab.frame_count(); ++f) take.lab.SetMissing(f, ear), take.lab.SetMissing(f, other);
  EXPECT_THROW(
      {
        try {
          prep::RunHeadFrame(take, context, {});
        } catch (const Error& error) {
          EXPECT_NE(std::string(error.what()).find("take " + take.id + ", head frame: no frame"), std::string::npos)
              << error.what();
          throw;
        }
      },
      Error);
}

TEST(HeadFrameOptions, CheckNamesTheField) {
  prep::HeadFrameOptions options;
  EXPECT_NO_THROW(options.Check());
  options.bone_tolerance_mm = -1;
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.min_references = 2;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("min_references = 2"), std::string::npos) << error.what();
  }
}

TEST(HeadAngles, RoundTripAndSimulatorConvention) {
  auto rng = Rng(7);
  std::uniform_real_distribution<double> angle(-0.5, 0.5);
  for (int i = 0; i < 100; ++i) {
    const double yaw = angle(rng), pitch = angle(rng), roll = angle(rng);
    const Eigen::Matrix3d r = prep::RotationFromHeadAngles(yaw, pitch, roll);
    const Eigen::Vector3d back = prep::HeadAnglesFromRotation(r);
    EXPECT_NEAR(back[0], yaw, 1e-12);
    EXPECT_NEAR(back[1], pitch, 1e-12);
    EXPECT_NEAR(back[2], roll, 1e-12);
  }
  // Positive pitch lifts the nose (+z forward turns toward +y up); positive yaw turns the face to
  // its left (+z toward +x), as in sim/head_motion.h.
  EXPECT_GT((prep::RotationFromHeadAngles(0, 0.1, 0) * Eigen::Vector3d::UnitZ()).y(), 0.09);
  EXPECT_GT((prep::RotationFromHeadAngles(0.1, 0, 0) * Eigen::Vector3d::UnitZ()).x(), 0.09);
}

TEST_F(HeadFrameSession, APaperScaleTakeIsSolvedFrameByFrame) {
  // One take tiled to 525 takes × 220 frames: the stage is per frame, so every tile's head frame
  // equals the source's. (Its speed is bench_prep_stages' BM_HeadFrame.)
  const SessionContext context = LoadContext(Session());
  PrepTake source = LoadTake(Session(), TakeIds().front());
  const std::int64_t frames = 525 * 220, n = source.lab.frame_count();
  PrepTake big = source;
  big.lab.ResizeFrames(frames);
  for (std::int64_t f = n; f < frames; ++f) {
    big.lab.positions.row(f) = source.lab.positions.row(f % n);
    big.lab.flags.row(f) = source.lab.flags.row(f % n);
  }
  const auto summary = prep::RunHeadFrame(big, context, {});
  prep::RunHeadFrame(source, context, {});
  EXPECT_EQ(summary.frames, frames);
  ASSERT_TRUE(big.head && source.head);
  ASSERT_EQ(big.head->frame_count(), frames);
  for (const std::int64_t f : {n, 7 * n + 3, frames - 1}) {
    const Eigen::ArrayXf tiled = big.head->positions.row(f).transpose().array(),
                        alone = source.head->positions.row(f % n).transpose().array();
    EXPECT_TRUE(((tiled == alone) || (tiled.isNaN() && alone.isNaN())).all()) << "frame " << f;
  }
}

}  // namespace
}  // namespace facecap::test
