// One actor in several sessions (simulate --actor-seed): sessions with one actor seed share the
// identity (face size, side gains, lag, movement amplitudes, posture directions) and differ by the
// documented per-session variation (markers re-glued, energy, speaking rate, posture amplitudes,
// skin-slide gains), which truth/session.json records; another actor seed is another person; and
// without --actor-seed (or with it equal to --seed) a session is byte for byte what it was.
#include <algorithm>
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "sim/actor_realistic.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

class ActorSessions : public ::testing::Test {
 protected:
  // reference: the actor's own session (actor seed = seed, not given); same: the same, the actor
  // seed given; other_day: the same actor, another session seed; other_actor: another actor
  // recorded with other_day's session seed.
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const std::uint64_t actor = Seed();
    Make("reference", actor, std::nullopt);
    Make("same", actor, actor);
    Make("other_day", actor + 1, actor);
    Make("other_actor", actor + 1, actor + 2);
  }
  static void Make(const std::string& name, std::uint64_t seed, std::optional<std::uint64_t> actor_seed) {
    sim::SimulationOptions options = SmallSession(dir_->path() / name, 2, {Emotion::kNeutral, Emotion::kSurprised}, seed);
    options.actor_model = sim::ActorModel::kRealistic;
    options.audio_rate_hz = 16000;
    options.actor_seed = actor_seed;
    sim::Simulate(options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session(const std::string& name) { return dir_->path() / name; }
  static nlohmann::json Truth(const std::string& name) { return ReadJson(Session(name) / "truth" / "session.json"); }
  static TempDir* dir_;
};
TempDir* ActorSessions::dir_ = nullptr;

std::map<std::string, Eigen::Vector3d> Neutrals(const fs::path& session) {
  std::map<std::string, Eigen::Vector3d> out;
  const nlohmann::json layout = ReadJson(session / "layout.json");
  for (const auto& marker : layout["markers"]) {
    const auto& p = marker["neutral_mm"];
    out[marker["name"].get<std::string>()] = {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
  }
  return out;
}

TEST_F(ActorSessions, WithoutAnActorSeedOrWithItEqualToTheSeedTheSessionIsUnchanged) {
  for (const std::string file : {"takes/s001-surprised-1/markers.c3d", "layout.json", "truth/session.json",
                                 "truth/s002-neutral-1/reference_slide.csv", "truth/s002-neutral-1/emotion.json"})
    EXPECT_EQ(ReadText(Session("reference") / file), ReadText(Session("same") / file)) << file;
  nlohmann::json info = ReadJson(Session("reference") / "session.json"), same = ReadJson(Session("same") / "session.json");
  info.erase("name");  // the folder's name
  same.erase("name");
  EXPECT_EQ(info, same);
  EXPECT_FALSE(Truth("reference").contains("session_variation"));
}

TEST_F(ActorSessions, TwoSessionsOfOneActorShareTheIdentity) {
  const nlohmann::json a = Truth("reference"), b = Truth("other_day");
  EXPECT_EQ(a["actor_scale"], b["actor_scale"]);
  EXPECT_EQ(a["actor_proportions"], b["actor_proportions"]);
  EXPECT_EQ(a["realistic_actor"]["side_gain"], b["realistic_actor"]["side_gain"]);
  EXPECT_EQ(a["realistic_actor"]["right_lag_s"], b["realistic_actor"]["right_lag_s"]);
  EXPECT_EQ(a["realistic_actor"]["background_mm"], b["realistic_actor"]["background_mm"]);
  // FAPU are the face's, not the markers': the same on both days.
  EXPECT_EQ(ReadJson(Session("reference") / "layout.json")["fapu"], ReadJson(Session("other_day") / "layout.json")["fapu"]);
  // Postures: the same direction, the amplitude scaled by the day's factor.
  const nlohmann::json& scale = b["session_variation"]["posture_scale"];
  int scaled = 0;
  for (const auto& [emotion, posture] : a["realistic_actor"]["posture_mm"].items()) {
    const double s = scale[emotion].get<double>();
    EXPECT_GE(s, 0.9);
    EXPECT_LE(s, 1.1);
    const auto& other = b["realistic_actor"]["posture_mm"][emotion];
    EXPECT_EQ(posture.size(), other.size()) << emotion;
    for (const auto& [action, mm] : posture.items()) {
      ASSERT_TRUE(other.contains(action)) << emotion << " " << action;
      EXPECT_NEAR(other[action].get<double>(), s * mm.get<double>(), 1e-9) << emotion << " " << action;
      ++scaled;
    }
  }
  EXPECT_GT(scaled, 30);
}

TEST_F(ActorSessions, TheOtherSessionDiffersByTheDocumentedAmounts) {
  const sim::SessionVariationOptions documented;
  const nlohmann::json v = Truth("other_day")["session_variation"];
  EXPECT_EQ(v["actor_seed"].get<std::uint64_t>(), Seed());
  // Markers re-glued: the layout's neutral positions moved by what truth says, within the radius.
  const auto before = Neutrals(Session("reference")), after = Neutrals(Session("other_day"));
  ASSERT_EQ(before.size(), after.size());
  double norm_sum = 0;
  for (const auto& [name, position] : before) {
    const auto& shift = v["marker_shift_mm"][name];
    const Eigen::Vector3d truth(shift[0].get<double>(), shift[1].get<double>(), shift[2].get<double>());
    EXPECT_LT((after.at(name) - position - truth).norm(), 1e-4) << name;  // layout.json rounds
    EXPECT_LE(truth.norm(), documented.reglue_mm) << name;
    norm_sum += truth.norm();
  }
  // Uniform in a ball: the mean distance is 3/4 of the radius.
  const double mean_norm = norm_sum / static_cast<double>(before.size());
  EXPECT_GT(mean_norm, 0.6 * documented.reglue_mm);
  EXPECT_LT(mean_norm, 0.9 * documented.reglue_mm);
  // The day's energy and rate, and the skin-slide gains, within their spreads and not all neutral.
  const double energy = v["energy"].get<double>(), rate = v["rate"].get<double>();
  EXPECT_LE(std::abs(energy - 1), documented.energy_spread);
  EXPECT_LE(std::abs(rate - 1), documented.rate_spread);
  EXPECT_NE(energy, 1.0);
  const sim::RealisticActorOptions defaults;
  const std::map<std::string, double> nominal{{"forehead_raise", defaults.forehead_slide_raise},
                                              {"forehead_lower", defaults.forehead_slide_lower},
                                              {"forehead_squeeze", defaults.forehead_slide_squeeze},
                                              {"ear_jaw", defaults.ear_slide_jaw}};
  for (const auto& [key, gain] : nominal) {
    const double s = v["slide_scale"][key].get<double>();
    EXPECT_LE(std::abs(s - 1), documented.slide_spread) << key;
    EXPECT_NEAR(v["slide_gain"][key].get<double>(), std::min(1.0, gain * s), 1e-12) << key;
  }
  // The day's tempo and energy reach every utterance: other_actor shares other_day's session
  // seed and so its per-utterance draws, so their factors differ by the two days' ratio exactly.
  const nlohmann::json w = Truth("other_actor")["session_variation"];
  for (const std::string id : {"s001-neutral-1", "s002-surprised-1"}) {
    const auto e1 = ReadJson(Session("other_day") / "truth" / id / "emotion.json");
    const auto e2 = ReadJson(Session("other_actor") / "truth" / id / "emotion.json");
    EXPECT_NEAR(e1["rate_factor"].get<double>() / e2["rate_factor"].get<double>(), rate / w["rate"].get<double>(), 1e-12) << id;
    EXPECT_NEAR(e1["articulation_factor"].get<double>() / e2["articulation_factor"].get<double>(),
                energy / w["energy"].get<double>(), 1e-12)
        << id;
  }
}

TEST_F(ActorSessions, AnotherActorSeedIsAnotherPerson) {
  const nlohmann::json b = Truth("other_day"), c = Truth("other_actor");
  EXPECT_NE(b["actor_scale"], c["actor_scale"]);
  EXPECT_NE(b["realistic_actor"]["right_lag_s"], c["realistic_actor"]["right_lag_s"]);
  int different_gains = 0;
  for (const auto& [action, gain] : b["realistic_actor"]["side_gain"].items())
    if (std::abs(gain.get<double>() - c["realistic_actor"]["side_gain"][action].get<double>()) > 0.01) ++different_gains;
  EXPECT_GE(different_gains, 10);  // 10 left/right pairs, 20 gains
  EXPECT_EQ(ReadJson(Session("other_actor") / "session.json")["actor_seed"], std::to_string(Seed() + 2));
}

TEST(SessionVariationOptions, CheckNamesTheField) {
  sim::SessionVariationOptions options;
  options.reglue_mm = -1;
  try {
    options.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("reglue_mm = -1"), std::string::npos) << error.what();
  }
  options = {};
  options.slide_spread = 1.0;
  EXPECT_THROW(options.Check(), OptionsError);
  sim::RealisticActorOptions actor;
  actor.session.rate_spread = std::nan("");
  EXPECT_THROW(actor.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::test
