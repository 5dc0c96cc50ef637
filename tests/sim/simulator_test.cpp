// The simulated session checked as physics, not as files: rigid reference markers, head poses
// that reproduce the lab markers, gaps where the take says, emotions that change articulation in
// the documented directions, truth FAPs that follow from truth markers, reproducibility.
#include <cmath>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/textgrid.h"
#include "core/marker_layout.h"
#include "core/mpeg4/fap_map.h"
#include "core/mpeg4/fapu.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

class SimulatedSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    summary_ = new sim::SimulationSummary(sim::Simulate(
        SmallSession(dir_->path() / "session", 3,
                     {Emotion::kNeutral, Emotion::kHappy, Emotion::kSad, Emotion::kAngry, Emotion::kSurprised}, Seed())));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete dir_;
  }
  static fs::path Session() { return dir_->path() / "session"; }
  static std::vector<std::string> TakeIds() {
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  static core::MarkerLayout Layout() { return core::MarkerLayout::Load(Session() / "layout.json"); }
  static TempDir* dir_;
  static sim::SimulationSummary* summary_;
};
TempDir* SimulatedSession::dir_ = nullptr;
sim::SimulationSummary* SimulatedSession::summary_ = nullptr;

TEST_F(SimulatedSession, WritesTheDocumentedLayout) {
  EXPECT_EQ(summary_->takes, 15);
  const auto ids = TakeIds();
  ASSERT_EQ(ids.size(), 15u);
  EXPECT_EQ(ids.front(), "s001-angry-1");
  for (const char* file : {"session.json", "layout.json", "prompts.tsv", "audio/session.wav", "labels/session.TextGrid",
                           "truth/session.json"})
    EXPECT_TRUE(fs::exists(Session() / file)) << file;
  for (const auto& id : ids) {
    for (const char* file : {"markers.c3d", "take.json"}) EXPECT_TRUE(fs::exists(Session() / "takes" / id / file)) << id << file;
    for (const char* file : {"markers_head.csv", "head_pose.csv", "phones.TextGrid", "faps.csv", "sync.json"})
      EXPECT_TRUE(fs::exists(Session() / "truth" / id / file)) << id << file;
  }
  const auto session = ReadJson(Session() / "session.json");
  EXPECT_EQ(session["marker_rate_hz"], 60.0);
  EXPECT_EQ(session["emotions"].size(), 5u);
  EXPECT_GT(session["fapu"]["mw0_mm"].get<double>(), 40.0);
  const core::MarkerLayout layout = Layout();
  EXPECT_EQ(layout.size(), 29);
  EXPECT_EQ(layout.IndicesWithRole(core::MarkerRole::kReference).size(), 4u);
}

TEST_F(SimulatedSession, ReferenceMarkersStayRigidWithinNoise) {
  const core::MarkerLayout layout = Layout();
  const auto refs = layout.IndicesWithRole(core::MarkerRole::kReference);
  for (const auto& id : TakeIds()) {
    const core::Take take = io::ReadC3d(Session() / "takes" / id / "markers.c3d");
    for (std::size_t a = 0; a < refs.size(); ++a)
      for (std::size_t b = a + 1; b < refs.size(); ++b) {
        const Eigen::Vector3d pa = *layout.markers[refs[a]].neutral_mm, pb = *layout.markers[refs[b]].neutral_mm;
        const double truth = (pa - pb).norm();
        double sum = 0, sum2 = 0;
        int n = 0;
        for (std::int64_t f = 0; f < take.frame_count(); ++f) {
          if (!take.IsPresent(f, refs[a]) || !take.IsPresent(f, refs[b])) continue;
          const double d = (take.Position(f, refs[a]) - take.Position(f, refs[b])).cast<double>().norm();
          sum += d - truth;
          sum2 += (d - truth) * (d - truth);
          ++n;
        }
        ASSERT_GT(n, 100);
        // σ of a distance between two points with 0.2 mm isotropic noise is 0.2·√2 ≈ 0.28 mm.
        EXPECT_NEAR(sum / n, 0.0, 0.1) << id;
        EXPECT_NEAR(std::sqrt(sum2 / n), 0.2 * std::sqrt(2.0), 0.08) << id;
      }
  }
}

TEST_F(SimulatedSession, HeadPoseMapsHeadFrameTruthOntoLabMarkers) {
  for (const auto& id : TakeIds()) {
    const core::Take take = io::ReadC3d(Session() / "takes" / id / "markers.c3d");
    const Csv head = ReadCsv(Session() / "truth" / id / "markers_head.csv");
    const Csv pose = ReadCsv(Session() / "truth" / id / "head_pose.csv");
    ASSERT_EQ(head.values.rows(), take.frame_count());
    ASSERT_EQ(pose.values.rows(), take.frame_count());
    EXPECT_EQ(pose.header[1], "r00");
    double sum2 = 0;
    int n = 0;
    double max_angle = 0;
    for (std::int64_t f = 0; f < take.frame_count(); ++f) {
      Eigen::Matrix3d r;
      for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = pose.values(f, 1 + k);
      const Eigen::Vector3d t(pose.values(f, 10), pose.values(f, 11), pose.values(f, 12));
      ASSERT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
      ASSERT_NEAR(r.determinant(), 1.0, 1e-9);
      max_angle = std::max(max_angle, Eigen::AngleAxisd(sim::LabFromHeadUpright().transpose() * r).angle());
      for (int m = 0; m < take.marker_count(); ++m) {
        if (!take.IsPresent(f, m)) continue;
        const Eigen::Vector3d in_head(head.values(f, 1 + 3 * m), head.values(f, 2 + 3 * m), head.values(f, 3 + 3 * m));
        sum2 += (r * in_head + t - take.Position(f, m).cast<double>()).squaredNorm();
        ++n;
      }
    }
    // The residual is exactly the tracker noise: 3 axes of σ = 0.2 mm.
    EXPECT_NEAR(std::sqrt(sum2 / n), 0.2 * std::sqrt(3.0), 0.03) << id;
    EXPECT_LT(max_angle, 16.0 * 3.14159265 / 180 * std::sqrt(3.0)) << id;
    EXPECT_GT(max_angle, 0.5 * 3.14159265 / 180) << id;  // the head does move
  }
}

TEST_F(SimulatedSession, GapsAndDropsAreWhereTakeJsonSays) {
  const core::MarkerLayout layout = Layout();
  int gaps = 0;
  for (const auto& id : TakeIds()) {
    const core::Take take = io::ReadC3d(Session() / "takes" / id / "markers.c3d");
    const auto json = ReadJson(Session() / "takes" / id / "take.json");
    EXPECT_EQ(json["frames"].get<std::int64_t>(), take.frame_count());
    core::ByteMatrix expected_missing = core::ByteMatrix::Zero(take.frame_count(), take.marker_count());
    for (const auto& gap : json["gaps"]) {
      const int m = layout.Find(gap["marker"].get<std::string>());
      ASSERT_GE(m, 0);
      const auto first = gap["first_frame"].get<std::int64_t>(), frames = gap["frames"].get<std::int64_t>();
      EXPECT_GE(frames, 1);
      EXPECT_LE(frames, 61);  // at most 1 s at 60 Hz (+ rounding)
      for (std::int64_t f = first; f < first + frames; ++f) expected_missing(f, m) = 1;
      ++gaps;
    }
    for (const auto& dropped : json["dropped_frames"]) expected_missing.row(dropped.get<std::int64_t>()).setOnes();
    for (std::int64_t f = 0; f < take.frame_count(); ++f)
      for (int m = 0; m < take.marker_count(); ++m)
        ASSERT_EQ(!take.IsPresent(f, m), expected_missing(f, m) == 1) << id << " frame " << f << " marker " << m;
  }
  EXPECT_EQ(gaps, summary_->gaps);
}

// Mean over speech frames of a head-frame measure, across all takes of one emotion.
double MeanOverEmotion(const fs::path& session, const std::string& emotion, const core::MarkerLayout& layout,
                       const std::function<double(const Eigen::VectorXd&)>& measure) {
  double sum = 0;
  int n = 0;
  for (const auto& entry : fs::directory_iterator(session / "truth")) {
    const std::string id = entry.path().filename().string();
    if (id.find("-" + emotion + "-") == std::string::npos) continue;
    const Csv head = ReadCsv(entry.path() / "markers_head.csv");
    for (Eigen::Index f = 0; f < head.values.rows(); ++f) {
      sum += measure(head.values.row(f).tail(3 * layout.size()).transpose());
      ++n;
    }
  }
  return sum / n;
}

TEST_F(SimulatedSession, EmotionsChangeArticulationInTheDocumentedDirections) {
  const core::MarkerLayout layout = Layout();
  const int left = layout.FindFeaturePoint("8.3"), right = layout.FindFeaturePoint("8.4");
  const int chin = layout.FindFeaturePoint("2.1"), brow = layout.FindFeaturePoint("4.3");
  auto spread = [&](const Eigen::VectorXd& x) { return x[3 * left] - x[3 * right]; };
  auto corner_height = [&](const Eigen::VectorXd& x) { return 0.5 * (x[3 * left + 1] + x[3 * right + 1]); };
  auto chin_height = [&](const Eigen::VectorXd& x) { return x[3 * chin + 1]; };
  auto brow_height = [&](const Eigen::VectorXd& x) { return x[3 * brow + 1]; };
  auto mean = [&](const char* emotion, auto measure) { return MeanOverEmotion(Session(), emotion, layout, measure); };
  EXPECT_GT(mean("happy", spread), mean("neutral", spread) + 2.0);
  EXPECT_GT(mean("neutral", spread), mean("sad", spread));
  EXPECT_GT(mean("happy", corner_height), mean("neutral", corner_height) + 2.0);
  EXPECT_LT(mean("sad", corner_height), mean("neutral", corner_height));
  EXPECT_LT(mean("angry", chin_height), mean("neutral", chin_height));  // angry opens the jaw more
  EXPECT_LT(mean("surprised", chin_height), mean("neutral", chin_height));
  EXPECT_LT(mean("angry", brow_height), mean("neutral", brow_height) - 1.0);
  EXPECT_GT(mean("surprised", brow_height), mean("neutral", brow_height) + 3.0);
  // Sad hypo-articulates: smaller jaw movements (standard deviation of the chin height).
  auto chin_spread_of = [&](const char* emotion) {
    const double m = mean(emotion, chin_height);
    return std::sqrt(mean(emotion, [&](const Eigen::VectorXd& x) { return std::pow(chin_height(x) - m, 2); }));
  };
  EXPECT_LT(chin_spread_of("sad"), 0.8 * chin_spread_of("neutral"));
  EXPECT_GT(chin_spread_of("angry"), 1.1 * chin_spread_of("neutral"));
}

TEST_F(SimulatedSession, TruthFapsFollowFromTruthMarkersThroughTheFapMap) {
  const core::MarkerLayout layout = Layout();
  const core::Fapu fapu = core::FapuForLayoutFile(Session() / "layout.json");
  const core::FapMap map = core::FapMap::Load(core::DataFile("fap_maps/paper29.json"), layout, fapu);
  for (const auto& id : TakeIds()) {
    const Csv head = ReadCsv(Session() / "truth" / id / "markers_head.csv");
    const Csv faps = ReadCsv(Session() / "truth" / id / "faps.csv");
    ASSERT_EQ(faps.header.size(), 39u);
    EXPECT_EQ(faps.header[1], "fap3");
    EXPECT_EQ(faps.header[38], "fap60");
    Eigen::MatrixXd facial(head.values.rows(), 3 * map.marker_count());
    for (int k = 0; k < map.marker_count(); ++k)
      facial.middleCols<3>(3 * k) = head.values.middleCols<3>(1 + 3 * layout.Find(map.marker_names()[k]));
    const Eigen::MatrixXd recomputed = map.ToFapFrames(facial);
    EXPECT_LT((recomputed - faps.values.rightCols(38)).cwiseAbs().maxCoeff(), 1e-6) << id;
    // Speech moves the jaw: FAP 3 (open_jaw) spans tens of FAPU.
    EXPECT_GT(faps.values.col(1).maxCoeff() - faps.values.col(1).minCoeff(), 50.0) << id;
  }
}

TEST_F(SimulatedSession, PhonesInTakeTimeMatchTheSpeech) {
  for (const auto& id : TakeIds()) {
    const core::Annotation labels = io::ReadTextGrid(Session() / "truth" / id / "phones.TextGrid");
    const core::LabelTier* phones = labels.FindTier("phones");
    ASSERT_NE(phones, nullptr);
    const auto json = ReadJson(Session() / "takes" / id / "take.json");
    const double duration = json["frames"].get<double>() / 60.0;
    EXPECT_NEAR(phones->intervals.back().end_s, duration, 1e-9);
    EXPECT_EQ(phones->intervals.front().label, "_");
    EXPECT_NEAR(phones->intervals.front().end_s, 0.5, 1e-9);  // pre-roll before the speech
    for (std::size_t k = 1; k < phones->intervals.size(); ++k)
      EXPECT_NEAR(phones->intervals[k].start_s, phones->intervals[k - 1].end_s, 1e-9);
    EXPECT_GT(phones->intervals.size(), 15u);
    ASSERT_NE(labels.FindTier("words"), nullptr);
  }
}

TEST(Simulator, SameSeedGivesByteIdenticalMarkerFiles) {
  TempDir dir;
  const auto options_a = SmallSession(dir / "a", 2, {Emotion::kHappy}, Seed() + 11);
  auto options_b = SmallSession(dir / "b", 2, {Emotion::kHappy}, Seed() + 11);
  options_b.threads = 1;  // and whatever the thread count
  auto options_c = SmallSession(dir / "c", 2, {Emotion::kHappy}, Seed() + 12);
  sim::Simulate(options_a);
  sim::Simulate(options_b);
  sim::Simulate(options_c);
  for (const char* take : {"s001-happy-1", "s002-happy-1"}) {
    const auto a = io::ReadFileBytes(dir / "a" / "takes" / take / "markers.c3d");
    EXPECT_EQ(a, io::ReadFileBytes(dir / "b" / "takes" / take / "markers.c3d")) << take;
    EXPECT_NE(a, io::ReadFileBytes(dir / "c" / "takes" / take / "markers.c3d")) << take;
  }
}

TEST(Simulator, BadOptionsFailBeforeAnyWork) {
  TempDir dir;
  auto expect_rejected = [&](sim::SimulationOptions options, const std::string& needle) {
    try {
      sim::Simulate(options);
      FAIL() << "accepted: " << needle;
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    }
    EXPECT_FALSE(fs::exists(options.out_dir)) << needle;
  };
  auto options = SmallSession(dir / "s", 1, {Emotion::kNeutral}, Seed());
  auto bad = options;
  bad.rate_hz = 0;
  expect_rejected(bad, "rate_hz = 0");
  bad = options;
  bad.tracker.noise_mm = -1;
  expect_rejected(bad, "noise_mm = -1");
  bad = options;
  bad.emotions.clear();
  expect_rejected(bad, "emotions");
  bad = options;
  bad.sentences = 100000;
  expect_rejected(bad, "sentences = 100000");
  bad = options;
  bad.voice = "xx-no-such-voice";
  expect_rejected(bad, "xx-no-such-voice");
}

TEST(Simulator, CohenMassaroGeneratorFollowsItsOwnParameters) {
  TempDir dir;
  auto options = SmallSession(dir / "cm", 1, {Emotion::kNeutral}, Seed());
  options.articulation = sim::ArticulationModel::kCohenMassaro;
  sim::Simulate(options);
  const fs::path truth = dir / "cm" / "truth" / "s001-neutral-1";
  const auto params = ReadJson(truth / "cohen_massaro.json");
  const core::Annotation labels = io::ReadTextGrid(truth / "phones.TextGrid");
  const core::VisemeMap visemes = core::VisemeMap::Default();
  std::vector<core::Segment> segments;
  for (const auto& phone : labels.FindTier("phones")->intervals)
    segments.push_back({phone.start_s, phone.end_s, *visemes.Lookup(core::PhoneSet::kEspeakSwedish, phone.label)});
  const Csv articulators = ReadCsv(truth / "articulators.csv");
  std::vector<double> times;
  for (Eigen::Index f = 0; f < articulators.values.rows(); ++f) times.push_back(f / 60.0);
  const auto& jaw = params["articulators"][0];
  EXPECT_EQ(jaw["name"], "jaw_open");
  core::CohenMassaroParameters p;
  p.target = jaw["target"].get<std::vector<double>>();
  for (std::size_t c = 0; c < p.target.size(); ++c)
    p.dominance.push_back({jaw["magnitude"][c], jaw["theta"][c], jaw["phi"][c], jaw["alpha"][c]});
  const Eigen::VectorXd z = core::EvaluateCohenMassaro(p, segments, times);
  // Neutral has no held posture on the jaw, so the articulator is the model's output exactly.
  EXPECT_LT((z - articulators.values.col(1)).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace facecap::test
