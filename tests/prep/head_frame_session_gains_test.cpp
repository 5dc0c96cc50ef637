// Prep's session slide gains (prep/head_frame_session_gains.h) on the realistic actor: RunPrep
// pools the takes' own slide-model fits and poses each sliding take again with them, exactly as
// head_frame_slide_test measures against truth; a take prepared alone gets the whole-session
// result from the other takes' recorded fits; a broken record is refused, not used; the option
// switches it off. (Accuracy against truth: head_frame_slide_test.)
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "prep/head_frame_session_gains.h"
#include "prep/pipeline.h"
#include "tests/prep/slide_session.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// RunHeadFrame's entries in a take's history (the newest last).
std::vector<nlohmann::json> HeadEntries(const fs::path& session, const std::string& id) {
  std::vector<nlohmann::json> entries;
  for (const auto& entry : core::TakeInfo::Load(session / "takes" / id / "take.json").history)
    if (prep::IsHeadFrameFitEntry(entry)) entries.push_back(entry.details);
  return entries;
}

prep::PrepOptions HeadOnly() {
  prep::PrepOptions options;
  options.stages = {core::Stage::kHeadFrame};
  options.threads = 2;
  return options;
}

const prep::TakeReport& Find(const prep::PrepReport& report, const std::string& id) {
  for (const auto& take : report.takes)
    if (take.id == id) return take;
  throw Error("no take " + id + " in the report");
}

class SessionSlideGains : public SlideSessionSuite {};

TEST_F(SessionSlideGains, PrepPosesTheSlidingTakesWithThePooledGainsAndAloneATakeGetsTheSameResult) {
  // What RunPrep should do, done by hand: every take's own fit, pooled; then each sliding take again.
  const prep::SessionContext context = prep::LoadSessionContext(Session());
  prep::HeadFrameModelBuilder builder;
  std::map<std::string, double> own_residual;
  for (const auto& id : SortedTakeIds(Session())) {
    prep::PrepTake take = LoadSessionTake(Session(), id);
    const auto summary = prep::RunHeadFrame(take, context, {});
    ASSERT_TRUE(prep::AddSlideGainRecord(builder, prep::SlideGainRecord(summary))) << id;
    if (summary.slide_model_frames > 0) own_residual[id] = summary.median_residual_mm;
  }
  ASSERT_GE(own_residual.size(), 3u);  // the surprised and angry takes, at least
  const prep::HeadFrameSessionModel pooled = builder.Build();
  ASSERT_TRUE(pooled.slide_gains.count("ForeheadLeft"));
  std::map<std::string, double> expected_residual;
  for (const auto& [id, residual] : own_residual) {
    prep::PrepTake take = LoadSessionTake(Session(), id);
    const auto summary = prep::RunHeadFrame(take, context, {}, &pooled);
    ASSERT_TRUE(summary.slide_model_session_gains) << id;
    expected_residual[id] = summary.median_residual_mm;
    EXPECT_NE(summary.median_residual_mm, residual) << id << ": the pooled gains change the pose";
  }

  const prep::PrepReport whole = prep::RunPrep(Session(), HeadOnly());
  ASSERT_EQ(whole.session_slide_gains["takes"].get<int>(), static_cast<int>(own_residual.size()));
  EXPECT_EQ(whole.session_slide_gains["recorded_takes"].get<int>(), 0);
  const auto& left = whole.session_slide_gains["gains"]["ForeheadLeft"];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(left[r][c].get<double>(), pooled.slide_gains.at("ForeheadLeft")(r, c), 1e-9);
  for (const auto& take : whole.takes) {
    SCOPED_TRACE(take.id);
    ASSERT_TRUE(take.ok) << take.error;
    const bool sliding = own_residual.count(take.id) > 0;
    EXPECT_EQ(take.stages.at("head")["session_slide_gains"].get<bool>(), sliding);
    if (sliding) {
      EXPECT_NEAR(take.head_residual_mm, expected_residual.at(take.id), 1e-9);
    }
    // One head-frame entry per run: the first pass's is replaced, and the take's own fit stays in it.
    const auto entries = HeadEntries(Session(), take.id);
    ASSERT_EQ(entries.size(), 1u);
    EXPECT_EQ(entries[0]["slide_model_session_gains"].get<bool>(), sliding);
    EXPECT_EQ(!prep::LastSlideGainRecord(core::TakeInfo::Load(Session() / "takes" / take.id / "take.json")).is_null(),
              sliding);
  }

  // One sliding take alone: the others' recorded fits join, so its pose is the whole run's.
  const std::string alone = own_residual.rbegin()->first;
  prep::PrepOptions subset = HeadOnly();
  subset.take_ids = {alone};
  const prep::PrepReport one = prep::RunPrep(Session(), subset);
  ASSERT_EQ(one.takes.size(), 1u);
  EXPECT_EQ(one.session_slide_gains["takes"].get<int>(), 1);
  EXPECT_EQ(one.session_slide_gains["recorded_takes"].get<int>(), static_cast<int>(own_residual.size()) - 1);
  EXPECT_NEAR(one.takes[0].head_residual_mm, Find(whole, alone).head_residual_mm, 1e-9);
  EXPECT_EQ(HeadEntries(Session(), alone).size(), 2u);

  // A peer whose record was tampered with is left out (with a warning), not used, not fatal.
  const std::string tampered = own_residual.begin()->first;
  const fs::path json_path = Session() / "takes" / tampered / "take.json";
  core::TakeInfo info = core::TakeInfo::Load(json_path);
  for (auto entry = info.history.rbegin(); entry != info.history.rend(); ++entry)
    if (prep::IsHeadFrameFitEntry(*entry)) {
      (*entry).details[prep::kSlideModelTakeFitKey]["ForeheadLeft"]["gain"] = {1.0, 2.0};
      break;
    }
  info.Save(json_path, /*durable=*/false);
  const prep::PrepReport without = prep::RunPrep(Session(), subset);
  ASSERT_TRUE(without.takes[0].ok) << without.takes[0].error;
  EXPECT_EQ(without.session_slide_gains["recorded_takes"].get<int>(), static_cast<int>(own_residual.size()) - 2);
  EXPECT_NE(without.takes[0].head_residual_mm, one.takes[0].head_residual_mm);
}

TEST_F(SessionSlideGains, SwitchedOffEachTakeKeepsItsOwnGains) {
  const prep::SessionContext context = prep::LoadSessionContext(Session());
  prep::PrepOptions options = HeadOnly();
  options.head_frame.session_slide_gains = false;
  const prep::PrepReport report = prep::RunPrep(Session(), options);
  EXPECT_TRUE(report.session_slide_gains.is_null());
  int sliding = 0;
  for (const auto& take : report.takes) {
    SCOPED_TRACE(take.id);
    ASSERT_TRUE(take.ok) << take.error;
    EXPECT_FALSE(take.stages.at("head")["session_slide_gains"].get<bool>());
    prep::PrepTake alone = LoadSessionTake(Session(), take.id);
    const auto summary = prep::RunHeadFrame(alone, context, options.head_frame);
    EXPECT_NEAR(take.head_residual_mm, summary.median_residual_mm, 1e-9);
    sliding += summary.slide_model_frames > 0 ? 1 : 0;
  }
  EXPECT_GE(sliding, 3);
}

TEST(SlideGainRecord, ABrokenRecordIsRefusedWithTheReason) {
  prep::HeadFrameModelBuilder builder;
  std::string why;
  nlohmann::json gain = nlohmann::json::array(), information = nlohmann::json::array();
  for (int k = 0; k < 9; ++k) gain.push_back(0.1 * k);
  for (int k = 0; k < 81; ++k) information.push_back(k % 10 == 0 ? 4.0 : 0.0);  // 4 · identity
  const nlohmann::json good = {{"ForeheadLeft", {{"gain", gain}, {"information", information}}}};
  ASSERT_TRUE(prep::AddSlideGainRecord(builder, good, &why)) << why;
  const auto model = builder.Build();
  EXPECT_NEAR(model.slide_gains.at("ForeheadLeft")(1, 2), 0.5, 1e-6);  // row-major: element 5

  nlohmann::json short_gain = good;
  short_gain["ForeheadLeft"]["gain"].erase(0);
  EXPECT_FALSE(prep::AddSlideGainRecord(builder, short_gain, &why));
  EXPECT_NE(why.find("ForeheadLeft"), std::string::npos) << why;
  EXPECT_NE(why.find("9 finite numbers"), std::string::npos) << why;
  nlohmann::json not_finite = good;
  not_finite["ForeheadLeft"]["information"][3] = "nan";
  EXPECT_FALSE(prep::AddSlideGainRecord(builder, not_finite, &why));
  EXPECT_NE(why.find("81 finite numbers"), std::string::npos) << why;
  nlohmann::json asymmetric = good;
  asymmetric["ForeheadLeft"]["information"][1] = 1.0;
  EXPECT_FALSE(prep::AddSlideGainRecord(builder, asymmetric, &why));
  EXPECT_NE(why.find("symmetric"), std::string::npos) << why;
  EXPECT_FALSE(prep::AddSlideGainRecord(builder, nlohmann::json::array(), &why));
  EXPECT_FALSE(prep::AddSlideGainRecord(builder, {{"ForeheadLeft", 3}}, &why));
  // Nothing refused reached the pool: the gain is still the good record's.
  EXPECT_NEAR(builder.Build().slide_gains.at("ForeheadLeft")(1, 2), 0.5, 1e-6);
}

}  // namespace
}  // namespace facecap::test
