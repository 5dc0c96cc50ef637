// The FAP stage against the simulator's truth FAPs: per-FAP error at the level the marker noise
// implies, the per-take rest neutral, NaN exactly where markers are missing, estimated FAPU, and
// the clear error for layouts that are not faces.
#include "prep/fap_stage.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/mpeg4/fap_table.h"
#include "core/mpeg4/fapu.h"
#include "prep/head_frame.h"
#include "prep/pipeline.h"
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

PrepTake LoadHeadFrameTake(const std::string& id, const SessionContext& context) {
  PrepTake take = prep::LoadPrepTake(context, id, /*unlabelled=*/false);
  prep::RunHeadFrame(take, context, {});
  return take;
}

// What marker noise alone does to each FAP: σ·‖row of M‖ / unit (FAPU).
Eigen::VectorXd ImpliedNoise(const core::FapMap& map) {
  return (kSigmaMm * map.m().rowwise().norm()).cwiseQuotient(map.unit_mm());
}

class FapSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::Simulate(SmallSession(dir_->path() / "session", 2, {Emotion::kHappy, Emotion::kAngry}, Seed() + 1));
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
TempDir* FapSession::dir_ = nullptr;

TEST_F(FapSession, LayoutNeutralFapsMatchTruthWithinImpliedNoise) {
  const SessionContext context = LoadContext(Session());
  const Eigen::VectorXd noise = ImpliedNoise(*context.fap_map);
  const std::vector<int> ids = core::MarkerFapIds();
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(38), count = Eigen::VectorXd::Zero(38);
  prep::FapOptions options;
  options.neutral_from_first_frames = false;  // the truth is measured from the layout neutral
  for (const auto& id : TakeIds()) {
    PrepTake take = LoadHeadFrameTake(id, context);
    const auto summary = prep::RunFaps(take, context, options);
    EXPECT_TRUE(summary.fapu_measured);
    EXPECT_EQ(summary.neutral_frames, 0);
    EXPECT_GT(summary.complete_frames, summary.frames / 2) << id;
    EXPECT_EQ(take.info.history.back().stage, core::Stage::kFaps);
    const Csv truth = ReadCsv(Session() / "truth" / id / "faps.csv");
    ASSERT_EQ(truth.values.rows(), take.faps.rows());
    ASSERT_EQ(take.faps.cols(), 38);
    for (int k = 0; k < 38; ++k) ASSERT_EQ(truth.header[static_cast<std::size_t>(k + 1)], "fap" + std::to_string(ids[static_cast<std::size_t>(k)]));
    for (Eigen::Index f = 0; f < take.faps.rows(); ++f)
      for (int k = 0; k < 38; ++k) {
        if (std::isnan(take.faps(f, k))) continue;
        sum_sq[k] += std::pow(take.faps(f, k) - truth.values(f, k + 1), 2);
        count[k] += 1;
      }
  }
  for (int k = 0; k < 38; ++k) {
    ASSERT_GT(count[k], 300) << "FAP " << ids[static_cast<std::size_t>(k)];
    const double rms = std::sqrt(sum_sq[k] / count[k]);
    std::printf("FAP %2d: RMS error %6.2f FAPU, implied noise %6.2f (ratio %.2f)\n", ids[static_cast<std::size_t>(k)], rms,
                noise[k], noise[k] > 0 ? rms / noise[k] : 0.0);
    if (noise[k] == 0) {
      EXPECT_LT(rms, 1e-9);  // a row without terms is constant
    } else {
      EXPECT_LE(rms, 3.0 * noise[k]) << "FAP " << ids[static_cast<std::size_t>(k)];
    }
  }
}

TEST_F(FapSession, RestNeutralShiftsEachTakeByItsPreRollPosture) {
  // With the take's own neutral X0, F_est − F_true = U⁻¹M(X − X_true) + U⁻¹M(X0_layout − X0): one
  // constant per take, fixed by the true markers over the rest window, plus noise.
  const SessionContext context = LoadContext(Session());
  const Eigen::VectorXd noise = ImpliedNoise(*context.fap_map);
  const auto& names = context.fap_map->marker_names();
  prep::FapOptions options;
  options.neutral_from_first_frames = true;
  for (const auto& id : TakeIds()) {
    PrepTake take = LoadHeadFrameTake(id, context);
    const auto summary = prep::RunFaps(take, context, options);
    EXPECT_EQ(summary.neutral_frames, static_cast<std::int64_t>(std::llround(options.neutral_window_s * take.lab.rate_hz)));
    EXPECT_EQ(summary.neutral_markers_from_layout, 0);
    const Csv truth = ReadCsv(Session() / "truth" / id / "faps.csv");
    const Csv truth_head = ReadCsv(Session() / "truth" / id / "markers_head.csv");
    // The true rest pose: per-coordinate median of the true markers over the window.
    Eigen::VectorXd rest(3 * static_cast<Eigen::Index>(names.size()));
    for (std::size_t k = 0; k < names.size(); ++k) {
      const auto column = std::find(truth_head.header.begin(), truth_head.header.end(), names[k] + "_x") - truth_head.header.begin();
      ASSERT_LT(column, static_cast<std::ptrdiff_t>(truth_head.header.size())) << names[k];
      for (int axis = 0; axis < 3; ++axis) {
        std::vector<double> window;
        for (std::int64_t f = 0; f < summary.neutral_frames; ++f) window.push_back(truth_head.values(f, column + axis));
        std::nth_element(window.begin(), window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2), window.end());
        rest[3 * static_cast<Eigen::Index>(k) + axis] = window[window.size() / 2];
      }
    }
    core::FapMap at_rest = *context.fap_map;
    at_rest.set_x0(rest);
    const Eigen::VectorXd expected_offset = at_rest.ToFaps(context.fap_map->x0()) - at_rest.f0();
    double worst_ratio = 0, worst_offset = 0, worst_offset_error = 0;
    for (int k = 0; k < 38; ++k) {
      if (noise[k] == 0) continue;
      std::vector<double> difference;
      for (Eigen::Index f = 0; f < take.faps.rows(); ++f)
        if (!std::isnan(take.faps(f, k))) difference.push_back(take.faps(f, k) - truth.values(f, k + 1));
      ASSERT_GT(difference.size(), 50u);
      double mean = 0, spread = 0;
      for (double d : difference) mean += d;
      mean /= static_cast<double>(difference.size());
      for (double d : difference) spread += (d - mean) * (d - mean);
      spread = std::sqrt(spread / static_cast<double>(difference.size()));
      const int fap = core::MarkerFapIds()[static_cast<std::size_t>(k)];
      EXPECT_LE(spread, 3.0 * noise[k]) << id << " FAP " << fap;
      // The window's median sits on the fade-in ramp of the posture, so it carries roughly one
      // sample's noise rather than noise/√frames: allow 2.5 × the per-frame FAP noise.
      EXPECT_NEAR(mean, expected_offset[k], 2.5 * noise[k]) << id << " FAP " << fap;
      worst_ratio = std::max(worst_ratio, spread / noise[k]);
      worst_offset = std::max(worst_offset, std::abs(expected_offset[k]) / noise[k]);
      worst_offset_error = std::max(worst_offset_error, std::abs(mean - expected_offset[k]) / noise[k]);
    }
    std::printf("%s: residual spread <= %.2f x noise; neutral offset vs layout up to %.1f x noise, matched to %.2f x noise\n",
                id.c_str(), worst_ratio, worst_offset, worst_offset_error);
  }
}

TEST_F(FapSession, MissingMarkersGiveNanOnlyInTheirRows) {
  const SessionContext context = LoadContext(Session());
  PrepTake take = LoadHeadFrameTake(TakeIds().front(), context);
  const int lower_lip = take.head->FindMarker(context.layout.markers[static_cast<std::size_t>(context.layout.FindFeaturePoint("8.2"))].name);
  for (std::int64_t f = 40; f < 50; ++f) take.head->SetMissing(f, lower_lip);
  take.head->flags(60, lower_lip) |= core::kInvalid;  // present but untrusted counts as missing
  prep::RunFaps(take, context, {});
  const int fap52 = core::MarkerFapIndex(52), fap31 = core::MarkerFapIndex(31), fap51 = core::MarkerFapIndex(51);
  for (std::int64_t f : {40, 45, 49, 60}) {
    EXPECT_TRUE(std::isnan(take.faps(f, fap52))) << f;
    EXPECT_FALSE(std::isnan(take.faps(f, fap31))) << f;
    EXPECT_FALSE(std::isnan(take.faps(f, fap51))) << f;
  }
}

TEST_F(FapSession, EstimatedFapuWhenNoneWasMeasured) {
  SessionContext context = LoadContext(Session());
  PrepTake measured = LoadHeadFrameTake(TakeIds().front(), context);
  PrepTake estimated = measured;
  prep::FapOptions options;
  options.neutral_from_first_frames = false;
  prep::RunFaps(measured, context, options);
  const core::Fapu measured_fapu = *context.fapu;
  context.fapu.reset();
  const auto summary = prep::RunFaps(estimated, context, options);
  EXPECT_FALSE(summary.fapu_measured);
  const core::Fapu expected = core::EstimateFapu(context.layout);
  EXPECT_DOUBLE_EQ(summary.fapu.mns0, expected.mns0);
  // Same displacements, other units: FAP 3 (MNS) scales by the ratio of the two MNS0.
  const int k = core::MarkerFapIndex(3);
  for (Eigen::Index f = 0; f < measured.faps.rows(); ++f)
    if (!std::isnan(measured.faps(f, k))) {
      EXPECT_NEAR(estimated.faps(f, k), measured.faps(f, k) * measured_fapu.mns0 / expected.mns0, 1e-6) << f;
    }
}

TEST_F(FapSession, NonFaceLayoutIsAClearError) {
  SessionContext context = LoadContext(Session());
  PrepTake take = LoadHeadFrameTake(TakeIds().front(), context);
  context.face_layout = false;
  context.fap_map.reset();
  try {
    prep::RunFaps(take, context, {});
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    EXPECT_EQ(std::string(error.what()), "take " + take.id + ", faps: the marker layout '" + context.layout.name +
                                             "' is not a face layout (needs MPEG-4 facial markers and a FAP map); skipped");
  }
  EXPECT_EQ(take.faps.size(), 0);
}

TEST_F(FapSession, NeedsTheHeadFrameFirst) {
  const SessionContext context = LoadContext(Session());
  PrepTake take;
  take.id = "s001-happy-1";
  try {
    prep::RunFaps(take, context, {});
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("take s001-happy-1, faps: no head-frame markers"), std::string::npos)
        << error.what();
  }
}

TEST(FapOptions, CheckNamesTheField) {
  prep::FapOptions options;
  EXPECT_NO_THROW(options.Check());
  options.neutral_window_s = 0;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("neutral_window_s = 0"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::test
