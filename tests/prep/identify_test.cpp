// Identify against the simulator's truth: unlabelled streams (fragments, ghosts, swapped
// fragments) come out with ≥ 99.9 % of samples bit-identical to the labelled capture, no ghost
// sample gets a label, a clean labelled take is left alone, a label swap is repaired, and input
// that is not the layout's face is refused with a clear error.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/marker_layout.h"
#include "prep/identify.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

prep::SessionContext Context(const fs::path& session) {
  prep::SessionContext context;
  context.session_dir = session;
  context.layout = core::MarkerLayout::Load(session / "layout.json");
  return context;
}

prep::PrepTake LoadTake(const fs::path& session, const std::string& id, const std::string& file) {
  prep::PrepTake take;
  take.id = id;
  take.take_dir = session / "takes" / id;
  take.lab = io::ReadC3d(take.take_dir / file);
  return take;
}

std::vector<std::string> TakeIds(const fs::path& session) {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(session / "takes")) ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

struct Score {
  std::int64_t truth = 0, right = 0, wrong = 0;  // wrong: a sample under a label it does not belong to
  double Accuracy() const { return truth ? static_cast<double>(right) / static_cast<double>(truth) : 1.0; }
};

// Right = the identified marker's sample equals the labelled capture's sample of that marker.
Score Compare(const core::Take& identified, const core::Take& labelled) {
  Score s;
  EXPECT_EQ(identified.frame_count(), labelled.frame_count());
  for (int m = 0; m < labelled.marker_count(); ++m) {
    const int o = identified.FindMarker(labelled.marker_names[m]);
    EXPECT_GE(o, 0) << labelled.marker_names[m];
    if (o < 0) continue;
    for (std::int64_t f = 0; f < labelled.frame_count(); ++f) {
      const bool have = identified.IsPresent(f, o);
      const bool close = have && labelled.IsPresent(f, m) &&
                         (identified.Position(f, o) - labelled.Position(f, m)).cwiseAbs().maxCoeff() <= 1e-4f;
      if (labelled.IsPresent(f, m)) ++s.truth, s.right += close;
      if (have && !close) ++s.wrong;
    }
  }
  return s;
}

// Samples of ghost tracks (truth marker null) that ended up under any label.
std::int64_t GhostSamplesLabelled(const fs::path& session, const std::string& id, const core::Take& unlabelled,
                                  const core::Take& identified) {
  const auto truth = ReadJson(session / "truth" / id / "tracker.json");
  std::int64_t n = 0;
  for (const auto& track : truth.at("unlabelled")) {
    if (!track.at("marker").is_null()) continue;
    const int c = unlabelled.FindMarker(track.at("track").get<std::string>());
    EXPECT_GE(c, 0);
    for (std::int64_t f = 0; f < unlabelled.frame_count(); ++f) {
      if (!unlabelled.IsPresent(f, c)) continue;
      for (int o = 0; o < identified.marker_count(); ++o)
        n += identified.IsPresent(f, o) && identified.Position(f, o) == unlabelled.Position(f, c);
    }
  }
  return n;
}

class IdentifySession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    auto options = SmallSession(dir_->path() / "session", 3, {Emotion::kNeutral, Emotion::kHappy, Emotion::kSurprised, Emotion::kAngry}, Seed());
    options.unlabelled = true;
    sim::Simulate(options);
    auto stressed = SmallSession(dir_->path() / "stressed", 2, {Emotion::kSad, Emotion::kHappy}, Seed() + 7);
    stressed.unlabelled = true;
    stressed.tracker.swap_rate_hz = 1.0;
    stressed.tracker.ghost_rate_hz = 3.0;
    stressed.tracker.gaps = sim::GapLevel::kHeavy;
    sim::Simulate(stressed);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "session"; }
  static fs::path Stressed() { return dir_->path() / "stressed"; }

  // Labels every take of a session and checks it against the labelled capture.
  static void CheckSession(const fs::path& session, double min_accuracy) {
    const auto context = Context(session);
    Score total;
    std::int64_t ghosts = 0;
    int swaps = 0, tracks = 0;
    double seconds = 0.0;
    std::int64_t frames = 0;
    for (const auto& id : TakeIds(session)) {
      auto take = LoadTake(session, id, "markers_unlabelled.c3d");
      const core::Take unlabelled = take.lab;
      const auto start = std::chrono::steady_clock::now();
      const auto summary = prep::RunIdentify(take, context, {});
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      frames += take.lab.frame_count();
      EXPECT_TRUE(summary.was_unlabelled);
      EXPECT_EQ(summary.labelled_samples, Compare(take.lab, take.lab).truth);
      EXPECT_EQ(take.lab.marker_names, context.layout.Names());
      const core::Take labelled = io::ReadC3d(session / "takes" / id / "markers.c3d");
      const Score s = Compare(take.lab, labelled);
      EXPECT_GE(s.Accuracy(), min_accuracy) << id << ": " << s.right << "/" << s.truth << ", wrong " << s.wrong;
      total.truth += s.truth, total.right += s.right, total.wrong += s.wrong;
      ghosts += GhostSamplesLabelled(session, id, unlabelled, take.lab);
      const auto truth = ReadJson(session / "truth" / id / "tracker.json");
      for (const auto& t : truth.at("unlabelled")) swaps += !t.at("swapped_to").is_null();
      tracks += summary.tracks_in;
      ASSERT_FALSE(take.info.history.empty());
      EXPECT_EQ(take.info.history.back().stage, core::Stage::kIdentify);
    }
    std::printf("[identify] %s: %lld/%lld right (%.4f %%), %lld wrong, %d tracks, %d swapped tracks, ghost samples labelled %lld\n",
                session.filename().string().c_str(), static_cast<long long>(total.right), static_cast<long long>(total.truth),
                100.0 * total.Accuracy(), static_cast<long long>(total.wrong), tracks, swaps, static_cast<long long>(ghosts));
    std::printf("[identify] %s: %.2f us per frame (%lld frames)\n", session.filename().string().c_str(),
                1e6 * seconds / static_cast<double>(std::max<std::int64_t>(1, frames)), static_cast<long long>(frames));
    EXPECT_GE(total.Accuracy(), 0.999);
    EXPECT_EQ(ghosts, 0);
  }
  static TempDir* dir_;
};
TempDir* IdentifySession::dir_ = nullptr;

TEST_F(IdentifySession, LabelsUnlabelledStreams) { CheckSession(Session(), 0.995); }

TEST_F(IdentifySession, LabelsStreamsWithManySwapsAndGhosts) { CheckSession(Stressed(), 0.995); }

TEST_F(IdentifySession, CleanLabelledTakeIsUnchanged) {
  const auto context = Context(Session());
  for (const auto& id : TakeIds(Session())) {
    auto take = LoadTake(Session(), id, "markers.c3d");
    const core::Take before = take.lab;
    const auto summary = prep::RunIdentify(take, context, {});
    EXPECT_FALSE(summary.was_unlabelled);
    EXPECT_EQ(summary.swaps_repaired, 0) << id;
    EXPECT_EQ(take.lab.marker_names, before.marker_names);
    const bool same_nan = (take.lab.positions.array().isNaN() == before.positions.array().isNaN()).all();
    EXPECT_TRUE(same_nan) << id;
    EXPECT_TRUE(take.lab.positions.array().isNaN().select(0.0f, take.lab.positions.array() - before.positions.array()).isZero(0.0f)) << id;
    EXPECT_EQ(take.lab.flags, before.flags) << id;
  }
}

TEST_F(IdentifySession, RepairCanBeSwitchedOff) {
  const auto context = Context(Session());
  const auto id = TakeIds(Session()).front();
  auto take = LoadTake(Session(), id, "markers.c3d");
  const int a = take.lab.FindMarker("UpperLipMid"), b = take.lab.FindMarker("UpperLipLeft");
  for (std::int64_t f = take.lab.frame_count() / 2; f < take.lab.frame_count(); ++f) {
    const Eigen::Vector3f pa = take.lab.Position(f, a);
    take.lab.Position(f, a) = take.lab.Position(f, b), take.lab.Position(f, b) = pa;
  }
  const core::Take swapped = take.lab;
  prep::IdentifyOptions options;
  options.repair_swaps = false;
  const auto summary = prep::RunIdentify(take, context, options);
  EXPECT_EQ(summary.swaps_repaired, 0);
  EXPECT_TRUE(take.lab.positions.array().isNaN().select(0.0f, take.lab.positions.array() - swapped.positions.array()).isZero(0.0f));
}

// Exchanges markers a and b from `from` on, as a tracker that confused two neighbours would.
void SwapLabels(core::Take& take, int a, int b, std::int64_t from) {
  for (std::int64_t f = from; f < take.frame_count(); ++f) take.ExchangeSamples(f, a, b);
}

TEST_F(IdentifySession, RepairsLabelSwaps) {
  const auto context = Context(Session());
  const auto ids = TakeIds(Session());
  const std::vector<std::pair<std::string, std::string>> pairs{
      {"UpperLipMid", "UpperLipLeft"}, {"LowerLipMid", "LowerLipRight"}, {"NostrilLeft", "NoseTip"}, {"BrowInnerLeft", "BrowMidLeft"}};
  Score total;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto take = LoadTake(Session(), ids[i], "markers.c3d");
    const core::Take truth = take.lab;
    const auto& [na, nb] = pairs[i % pairs.size()];
    const std::int64_t at = take.lab.frame_count() / 3 + static_cast<std::int64_t>(7 * i);
    SwapLabels(take.lab, take.lab.FindMarker(na), take.lab.FindMarker(nb), at);
    ASSERT_LT(Compare(take.lab, truth).Accuracy(), 0.99);
    const auto summary = prep::RunIdentify(take, context, {});
    EXPECT_GE(summary.swaps_repaired, 1) << ids[i] << " " << na << "/" << nb;
    const Score s = Compare(take.lab, truth);
    EXPECT_GE(s.Accuracy(), 0.999) << ids[i] << " " << na << "/" << nb;
    total.truth += s.truth, total.right += s.right;
  }
  std::printf("[identify] swap repair: %lld/%lld right (%.4f %%)\n", static_cast<long long>(total.right),
              static_cast<long long>(total.truth), 100.0 * total.Accuracy());
}

TEST_F(IdentifySession, RandomPointsAreRefused) {
  const auto context = Context(Session());
  prep::PrepTake take;
  take.id = "random-1";
  std::vector<std::string> names;
  for (int i = 0; i < 30; ++i) names.push_back("U" + std::to_string(i + 1));
  take.lab = core::Take(names, 20, 60.0);
  auto rng = Rng(5);
  std::uniform_real_distribution<float> u(-800.0f, 800.0f);
  for (std::int64_t f = 0; f < 20; ++f)
    for (int c = 0; c < 30; ++c) {
      take.lab.Position(f, c) = Eigen::Vector3f(u(rng), u(rng), u(rng) + 1000.0f);
      take.lab.flags(f, c) = core::kMeasured;
    }
  try {
    prep::RunIdentify(take, context, {});
    FAIL() << "random points were labelled";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("take random-1, identify: no frame matches the neutral template of layout"), std::string::npos) << what;
    EXPECT_NE(what.find("within 8.0 mm"), std::string::npos) << what;
  }
}

TEST_F(IdentifySession, BodyCaptureIsRefused) {
  // A body-sized configuration: the face template scaled ×4 (no scale in the registration).
  const auto context = Context(Session());
  prep::PrepTake take;
  take.id = "body-1";
  std::vector<std::string> names;
  for (int i = 0; i < context.layout.size(); ++i) names.push_back("U" + std::to_string(i + 1));
  take.lab = core::Take(names, 10, 60.0);
  for (std::int64_t f = 0; f < 10; ++f)
    for (int m = 0; m < context.layout.size(); ++m) {
      take.lab.Position(f, m) = (4.0 * *context.layout.markers[m].neutral_mm).cast<float>();
      take.lab.flags(f, m) = core::kMeasured;
    }
  EXPECT_THROW(prep::RunIdentify(take, context, {}), Error);
}

TEST_F(IdentifySession, EmptyUnlabelledTakeComesOutEmpty) {
  const auto context = Context(Session());
  prep::PrepTake take;
  take.id = "empty-1";
  take.lab = core::Take({"U1", "U2"}, 5, 60.0);
  const auto summary = prep::RunIdentify(take, context, {});
  EXPECT_EQ(take.lab.marker_names, context.layout.Names());
  EXPECT_EQ(take.lab.frame_count(), 5);
  EXPECT_EQ(summary.labelled_samples, 0);
}

TEST(IdentifyOptions, CheckNamesTheField) {
  prep::IdentifyOptions options;
  EXPECT_NO_THROW(options.Check());
  options.gate_mm = 0;
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.registration_tolerance_mm = -1;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("registration_tolerance_mm"), std::string::npos);
  }
}

}  // namespace
}  // namespace facecap::test
