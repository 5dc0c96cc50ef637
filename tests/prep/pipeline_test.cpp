// The prep pipeline end to end: a simulated session from raw takes to corpus.h5 with every stage,
// take.json history and per-take reports; a real body capture (QTM's Qualisys.c3d) where the face
// stages say clearly that they do not apply while gaps and filtering still run; bad input
// that names the take, the stage and what was searched; and prep of one take of three, which
// writes that take only and gets the same sync as a whole-session run.
#include <hdf5.h>

#include <algorithm>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/take_info.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

sim::SimulationOptions SmallSession(const fs::path& out) {
  sim::SimulationOptions options;
  options.out_dir = out;
  options.sentences = 2;
  options.emotions = {core::Emotion::kNeutral, core::Emotion::kAngry};
  options.seed = Seed();
  return options;
}

TEST(PrepPipeline, SimulatedSessionBecomesACorpus) {
  TempDir dir;
  sim::Simulate(SmallSession(dir / "s"));
  prep::PrepOptions options;
  options.export_split.test_sentences_per_emotion = 1;
  const prep::PrepReport report = prep::RunPrep(dir / "s", options);
  ASSERT_EQ(report.takes.size(), 4u);
  for (const auto& take : report.takes) {
    EXPECT_TRUE(take.ok) << take.id << ": " << take.failed_stage << ": " << take.error;
    EXPECT_GT(take.frames, 100);
    EXPECT_LT(take.head_residual_mm, 0.4);   // four references with 0.2 mm noise
    EXPECT_LT(take.sync_jitter_ms, 0.05);
    for (const char* stage : {"head", "gaps", "filter", "sync", "labels", "faps"})
      EXPECT_TRUE(take.stages.contains(stage)) << take.id << " " << stage;
    const auto json = nlohmann::json::parse(ReadText(dir / "s" / "takes" / take.id / "take.json"));
    EXPECT_EQ(json["history"].back()["stage"], "prep");
    EXPECT_TRUE(fs::exists(dir / "s" / "takes" / take.id / "audio.wav")) << take.id;
  }
  ASSERT_EQ(report.corpus, dir / "s" / "corpus.h5");
  const hid_t file = H5Fopen(report.corpus.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t group = H5Gopen2(file, "/utterances/s001-angry-1", H5P_DEFAULT);
  ASSERT_GE(group, 0);
  const hid_t faps = H5Dopen2(group, "faps", H5P_DEFAULT);
  ASSERT_GE(faps, 0);
  const hid_t space = H5Dget_space(faps);
  hsize_t dims[2] = {0, 0};
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[1], 38u);
  for (const auto& take : report.takes)
    if (take.id == "s001-angry-1") {
      EXPECT_EQ(static_cast<std::int64_t>(dims[0]), take.frames);
    }
  H5Sclose(space);
  H5Dclose(faps);
  H5Gclose(group);
  H5Fclose(file);
}

// A session folder around a real body capture, with a layout of "other" markers.
fs::path BodySession(const TempDir& dir, const fs::path& c3d) {
  const core::Take take = io::ReadC3d(c3d);
  const fs::path session = dir / "body";
  fs::create_directories(session / "takes" / "walk-neutral-1");
  core::SessionInfo info;
  info.name = "body";
  info.marker_rate_hz = take.rate_hz;
  info.marker_layout = "layout.json";
  info.Save(session / "session.json");
  core::MarkerLayout layout;
  layout.name = "qualisys-body";
  for (const auto& name : take.marker_names) layout.markers.push_back({name, "", core::MarkerRole::kOther, std::nullopt, ""});
  io::WriteFileAtomically(session / "layout.json", layout.ToJsonText());
  fs::copy_file(c3d, session / "takes" / "walk-neutral-1" / "markers.c3d");
  io::WriteFileAtomically(session / "takes" / "walk-neutral-1" / "take.json",
                          nlohmann::json{{"take_id", "walk-neutral-1"}, {"emotion", "neutral"}, {"rate_hz", take.rate_hz},
                                         {"frames", take.frame_count()}}.dump());
  return session;
}

// Samples filled or edited in the studio are kept as flag runs in take.json ("studio"), since
// markers.c3d cannot carry them; prep applies them when it loads the take, so they reach the
// corpus as filled / edited, not as measured.
TEST(PrepPipeline, StudioFlagsReachTheCorpus) {
  TempDir dir;
  sim::Simulate(SmallSession(dir / "s"));
  const std::string id = "s001-neutral-1";
  const fs::path take_json = dir / "s" / "takes" / id / "take.json";
  const core::Take markers = io::ReadC3d(dir / "s" / "takes" / id / "markers.c3d");
  const int marker = markers.FindMarker("LowerLipMid");
  ASSERT_GE(marker, 0);
  // Two runs on samples the tracker did measure, well inside the take.
  std::vector<std::int64_t> present;
  for (std::int64_t f = 20; f < markers.frame_count() - 20 && present.size() < 12; ++f)
    if (markers.IsPresent(f, marker)) present.push_back(f);
  ASSERT_EQ(present.size(), 12u);
  const std::uint8_t filled = core::kFilled | core::kEdited, edited = core::kEdited;
  core::TakeInfo info = core::TakeInfo::Load(take_json);
  info.studio = core::StudioState{"markers_original.c3d",
                                  {{"LowerLipMid", present[0], 1, filled}, {"LowerLipMid", present[6], 1, edited}}};
  info.Save(take_json);

  prep::PrepOptions options;
  options.export_split.test_sentences_per_emotion = 1;
  const prep::PrepReport report = prep::RunPrep(dir / "s", options);
  for (const auto& take : report.takes) ASSERT_TRUE(take.ok) << take.id << ": " << take.error;
  const prep::Corpus corpus = prep::ReadCorpus(report.corpus);
  const prep::CorpusUtterance* utterance = nullptr;
  for (const auto& u : corpus.utterances)
    if (u.id == id) utterance = &u;
  ASSERT_NE(utterance, nullptr);
  const auto names = corpus.marker_names;
  const auto column = std::find(names.begin(), names.end(), "LowerLipMid") - names.begin();
  const auto flag = [&](std::int64_t f) {
    return utterance->flags[static_cast<std::size_t>(f * static_cast<std::int64_t>(names.size()) + column)];
  };
  EXPECT_EQ(flag(present[0]) & (core::kFilled | core::kEdited), filled);
  EXPECT_EQ(flag(present[6]) & (core::kFilled | core::kEdited), edited);
  // Its neighbours stay as the tracker measured them.
  EXPECT_EQ(flag(present[3]) & (core::kFilled | core::kEdited), 0);
  EXPECT_TRUE(flag(present[3]) & core::kMeasured);
}

TEST(PrepPipeline, RealBodyCaptureGetsGapsAndFilterAndAClearFaceReport) {
  FACECAP_REAL_FILE(qualisys, "c3d/qtm/Qualisys.c3d");
  TempDir dir;
  const fs::path session = BodySession(dir, qualisys);
  prep::PrepOptions options;
  options.stages = prep::ParseStages("head,gaps,filter,faps");
  const prep::PrepReport report = prep::RunPrep(session, options);
  ASSERT_EQ(report.takes.size(), 1u);
  const auto& take = report.takes[0];
  ASSERT_TRUE(take.stages.contains("head"));
  EXPECT_NE(take.stages["head"]["skipped"].get<std::string>().find("not a face layout"), std::string::npos);
  EXPECT_TRUE(take.stages.contains("gaps"));
  EXPECT_TRUE(take.stages.contains("filter"));
  EXPECT_GT(take.stages["filter"]["runs_filtered"].get<int>(), 0);
  EXPECT_FALSE(take.ok);
  EXPECT_EQ(take.failed_stage, "faps");
  EXPECT_NE(take.error.find("not a face layout"), std::string::npos) << take.error;
  EXPECT_EQ(take.frames, 340);
}

TEST(PrepPipeline, BadInputNamesTakeStageAndWhatWasSearched) {
  TempDir dir;
  sim::Simulate(SmallSession(dir / "s"));
  fs::remove_all(dir / "s" / "labels");  // no aligner output
  prep::PrepOptions options;
  options.stages = prep::ParseStages("head,sync,labels");
  const prep::PrepReport report = prep::RunPrep(dir / "s", options);
  for (const auto& take : report.takes) {
    EXPECT_FALSE(take.ok);
    EXPECT_EQ(take.failed_stage, "labels");
    EXPECT_NE(take.error.find(take.id), std::string::npos) << take.error;
    EXPECT_NE(take.error.find("labels"), std::string::npos) << take.error;
  }
  EXPECT_THROW(prep::ParseStages("head,wash"), OptionsError);
  EXPECT_THROW(prep::RunPrep(dir / "nowhere", {}), Error);
}

TEST(PrepPipeline, SelectedTakesOnlyWritesThoseAndFitsSyncOverTheSession) {
  TempDir dir;
  sim::SimulationOptions simulation = SmallSession(dir / "s");
  simulation.sentences = 3;
  simulation.emotions = {core::Emotion::kNeutral};
  sim::Simulate(simulation);
  const fs::path session = dir / "s";
  const std::vector<std::string> all = prep::SelectPrepTakes(session, {});
  ASSERT_EQ(all.size(), 3u);
  std::map<std::string, std::string> before;
  for (const auto& id : all) before[id] = ReadText(session / "takes" / id / "take.json");

  prep::PrepOptions options;
  options.export_split.test_sentences_per_emotion = 1;
  options.take_ids = {all[1]};
  const prep::PrepReport report = prep::RunPrep(session, options);
  ASSERT_EQ(report.takes.size(), 1u);
  const prep::TakeReport& take = report.takes[0];
  EXPECT_EQ(take.id, all[1]);
  EXPECT_TRUE(take.ok) << take.failed_stage << ": " << take.error;
  for (const char* stage : {"head", "gaps", "filter", "sync", "labels", "faps"})
    EXPECT_TRUE(take.stages.contains(stage)) << stage;
  // Sync was fitted with the other takes' captures too: the offset is the simulator's.
  const auto truth = nlohmann::json::parse(ReadText(session / "truth" / all[1] / "sync.json"));
  EXPECT_NEAR(take.stages["sync"]["offset_s"].get<double>(), truth["offset_s"].get<double>(), 1e-4);
  // The selected take has its prep history and audio; the others are byte for byte as they were.
  const auto json = nlohmann::json::parse(ReadText(session / "takes" / all[1] / "take.json"));
  EXPECT_EQ(json["history"].back()["stage"], "prep");
  EXPECT_TRUE(json["history"].back()["ok"].get<bool>());
  EXPECT_TRUE(fs::exists(session / "takes" / all[1] / "audio.wav"));
  for (const std::string& other : {all[0], all[2]}) {
    EXPECT_EQ(ReadText(session / "takes" / other / "take.json"), before[other]) << other;
    EXPECT_FALSE(fs::exists(session / "takes" / other / "audio.wav")) << other;
  }
  // A subset does not replace the session's corpus…
  EXPECT_TRUE(report.corpus.empty());
  EXPECT_FALSE(fs::exists(session / "corpus.h5"));
  EXPECT_NE(report.export_note.find("1 of the session's 3 takes were selected (1 prepared)"), std::string::npos) << report.export_note;
  // …but goes to a corpus named explicitly.
  options.corpus = dir / "one.h5";
  EXPECT_EQ(prep::RunPrep(session, options).corpus, dir / "one.h5");
  EXPECT_TRUE(fs::exists(dir / "one.h5"));
  EXPECT_FALSE(fs::exists(session / "corpus.h5"));
}

TEST(PrepPipeline, UnknownTakeIdsAreNamedBeforeAnythingIsWritten) {
  TempDir dir;
  sim::Simulate(SmallSession(dir / "s"));
  const fs::path session = dir / "s";
  const std::vector<std::string> all = prep::SelectPrepTakes(session, {});
  const std::string before = ReadText(session / "takes" / all[0] / "take.json");
  prep::PrepOptions options;
  options.take_ids = {all[0], "s009-happy-1", "nope"};
  try {
    prep::RunPrep(session, options);
    ADD_FAILURE() << "no error for unknown takes";
  } catch (const Error& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("has no takes s009-happy-1, nope"), std::string::npos) << what;
    EXPECT_NE(what.find(session.string()), std::string::npos) << what;
  }
  EXPECT_EQ(ReadText(session / "takes" / all[0] / "take.json"), before);
  options.take_ids = {all[0], all[0]};
  EXPECT_THROW(options.Check(), OptionsError);
  options.take_ids = {""};
  EXPECT_THROW(options.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::test
