// core::TakeInfo, the typed take.json: round trips that keep unknown keys, errors that name the
// file and the field, legacy history names, the take-numbering rule, the catalog status a history
// supports, and the studio's flag runs.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/take.h"
#include "core/take_info.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

namespace fs = std::filesystem;

TakeInfo FullRecord() {
  TakeInfo info;
  info.take_id = "s014-angry-2";
  info.sentence_id = "s014";
  info.text = "Hej på dig";
  info.emotion = "angry";
  info.take_number = 2;
  info.notes = "cough at the end";
  info.rate_hz = 60;
  info.frames = 300;
  info.first_frame = 5;
  info.capture_start_s = 12.25;
  info.timecode = "10:20:30:10";
  info.timecode_fps = 25;
  info.markers_unlabelled = "markers_unlabelled.c3d";
  info.audio_file = "audio/s014-angry-2.wav";
  info.dropped_frames = {7, 8, 200};
  info.gaps = {{"LowerLipMid", 10, 4, "occluded"}};
  info.status = "recorded";
  RecordingInfo recording;
  recording.tracker_first_frame = 4711;
  recording.dropped_frame_count = 3;
  recording.duplicate_frames = 1;
  recording.journal = "journal.fcj";
  recording.journal_bytes = 123456;
  recording.journal_closed = true;
  recording.events = {{0.5, "capture-started", "QTM"}};
  recording.warnings = {"analog left out"};
  recording.audio_rate_hz = 48000;
  recording.audio_samples = 250000;
  recording.audio_offset_estimate_s = 0.251;
  info.recording = recording;
  info.studio = StudioState{"markers_original.c3d", {{"LowerLipMid", 10, 4, kFilled | kEdited}}};
  info.AddHistory(Stage::kRecord, {{"frames_received", 297}});
  info.AddHistory(Stage::kSync, {{"step", "fit"}, {"offset_s", 1.5}});
  return info;
}

TEST(TakeInfo, RoundTripsEveryFieldAndKeepsUnknownKeys) {
  TakeInfo info = FullRecord();
  info.extra["lab_specific"] = {{"room", 3}};
  const TakeInfo again = TakeInfo::FromJsonText(info.ToJsonText(), "take.json");
  EXPECT_EQ(again.take_id, info.take_id);
  EXPECT_EQ(again.text, "Hej på dig");
  EXPECT_EQ(again.notes, info.notes);
  EXPECT_EQ(again.first_frame, 5);
  EXPECT_EQ(again.capture_start_s, 12.25);
  EXPECT_EQ(again.timecode, info.timecode);
  EXPECT_EQ(again.timecode_fps, 25);
  EXPECT_EQ(again.audio_file, info.audio_file);
  EXPECT_EQ(again.dropped_frames, info.dropped_frames);
  EXPECT_EQ(again.gaps, info.gaps);
  ASSERT_TRUE(again.recording);
  EXPECT_EQ(*again.recording, *info.recording);
  ASSERT_TRUE(again.studio);
  EXPECT_EQ(*again.studio, *info.studio);
  ASSERT_EQ(again.history.size(), 2u);
  EXPECT_EQ(again.history[1].stage, Stage::kSync);
  EXPECT_EQ(again.history[1].details["offset_s"], 1.5);
  EXPECT_FALSE(again.history[1].utc.empty());
  EXPECT_EQ(again.extra["lab_specific"]["room"], 3);
  // A second round trip is byte-identical: nothing drifts through load and save.
  EXPECT_EQ(again.ToJsonText(), info.ToJsonText());
}

TEST(TakeInfo, ErrorsNameTheFileAndTheField) {
  const auto message = [](const std::string& text) {
    try {
      TakeInfo::FromJsonText(text, "/s/takes/t-1/take.json");
    } catch (const FormatError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const std::string base = R"("take_id":"t-1","rate_hz":60,"frames":10)";
  EXPECT_NE(message("{" + base + R"(,"timecode_fps":"30"})").find("/s/takes/t-1/take.json: take.json field \"timecode_fps\": an integer, found a string"),
            std::string::npos)
      << message("{" + base + R"(,"timecode_fps":"30"})");
  EXPECT_NE(message(R"({"take_id":"t-1","frames":10})").find("field \"rate_hz\": the marker rate in Hz, but it is missing"),
            std::string::npos);
  EXPECT_NE(message(R"({"rate_hz":60,"frames":10})").find("field \"take_id\""), std::string::npos);
  EXPECT_NE(message("{" + base + R"(,"gaps":[{"marker":"A","first_frame":1,"frames":"x"}]})").find("field \"gaps[0].frames\""),
            std::string::npos);
  EXPECT_NE(message("{" + base + R"(,"history":[{"stage":"prep"},7]})").find("field \"history[1]\": an object, found a number"),
            std::string::npos);
  EXPECT_NE(message("{" + base + R"(,"version":2})").find("newer facecap"), std::string::npos);
  EXPECT_NE(message("{" + base + R"(,"format":"facecap-session"})").find("field \"format\""), std::string::npos);
  EXPECT_NE(message("{" + base + R"(,"dropped_frames":[10]})").find("dropped_frames = 10 must be a row"), std::string::npos);
  EXPECT_NE(message(R"({"take_id":"a/b","rate_hz":60,"frames":10})").find("path separator"), std::string::npos);
  EXPECT_NE(message("[1,2]").find("a JSON object describing a take, found an array"), std::string::npos);
  EXPECT_NE(message("{" + base + ",").find("at byte"), std::string::npos);
}

TEST(TakeInfo, NullMeansUnknownAsRecordersWriteIt) {
  // The recorder writes timecode without timecode_fps, and null for an unknown audio file.
  const TakeInfo info = TakeInfo::FromJsonText(
      R"({"take_id":"t-1","rate_hz":60,"frames":10,"timecode":"01:00:00:00","timecode_fps":null,"audio_file":null,
          "capture_start_s":null})",
      "take.json");
  EXPECT_EQ(info.timecode, "01:00:00:00");
  EXPECT_FALSE(info.timecode_fps);
  EXPECT_FALSE(info.audio_file);
  EXPECT_FALSE(info.capture_start_s);
  EXPECT_EQ(info.first_frame, 1);
  EXPECT_EQ(info.markers, "markers.c3d");
}

TEST(TakeInfo, LegacyHistoryNamesReadAsTheStageVocabulary) {
  const TakeInfo info = TakeInfo::FromJsonText(
      R"({"take_id":"t-1","rate_hz":60,"frames":10,"history":[{"stage":"head frame"},{"stage":"gap_fill"},
          {"stage":"sync fit","offset_s":2.5},{"stage":"a future stage","x":1}]})",
      "take.json");
  ASSERT_EQ(info.history.size(), 4u);
  EXPECT_EQ(info.history[0].stage, Stage::kHeadFrame);
  EXPECT_EQ(info.history[1].stage, Stage::kGaps);
  EXPECT_EQ(info.history[2].stage, Stage::kSync);
  EXPECT_EQ(info.history[2].details["step"], "fit");
  ASSERT_NE(info.LastEntry(Stage::kSync, "offset_s"), nullptr);
  EXPECT_EQ(info.history[3].stage, Stage::kOther);
  // An unknown stage keeps its name through a save.
  const nlohmann::json saved = nlohmann::json::parse(info.ToJsonText());
  EXPECT_EQ(saved["history"][3]["stage"], "a future stage");
  EXPECT_EQ(saved["history"][0]["stage"], "head");
  for (const Stage stage : {Stage::kSimulate, Stage::kRecord, Stage::kAudioImport, Stage::kHeadFrame, Stage::kStudioTrim})
    EXPECT_EQ(ParseStage(ToString(stage)), stage);
  EXPECT_FALSE(ParseStage("other"));
}

TEST(TakeInfo, SaveIsAtomicAndChecked) {
  test::TempDir dir;
  const fs::path path = dir / "take.json";
  FullRecord().Save(path);
  EXPECT_EQ(TakeInfo::Load(path).take_id, "s014-angry-2");
  TakeInfo bad = FullRecord();
  bad.rate_hz = 0;
  const std::string before = test::ReadText(path);
  EXPECT_THROW(bad.Save(path), OptionsError);
  EXPECT_EQ(test::ReadText(path), before);  // the file on disk is untouched
  EXPECT_THROW(TakeInfo::Load(dir / "missing.json"), IoError);
}

TEST(TakeInfo, OneNumberingRuleNeverReusesANumber) {
  test::TempDir session;
  EXPECT_EQ(NextTakeNumber(session.path(), "s001", "happy"), 1);  // no takes/ at all
  for (const char* name : {"s001-happy-1", "s001-happy-3", "s001-happy-x", "s001-happy-10b", "s001-sad-7", "s0011-happy-9"})
    fs::create_directories(session / "takes" / name);
  // 2 is free, but a take 3 exists (2 was deleted, or rejected and removed): the next is 4.
  EXPECT_EQ(NextTakeNumber(session.path(), "s001", "happy"), 4);
  EXPECT_EQ(NextTakeNumber(session.path(), "s001", "sad"), 8);
  EXPECT_EQ(NextTakeNumber(session.path(), "s002", "happy"), 1);
  EXPECT_EQ(MakeTakeId("s001", "happy", 4), "s001-happy-4");
}

TEST(TakeInfo, ProgressStatusFollowsTheHistory) {
  TakeInfo info = FullRecord();
  EXPECT_EQ(ProgressStatus(info), "recorded");
  info.AddHistory(Stage::kGaps);
  EXPECT_EQ(ProgressStatus(info), "cleaned");
  info.AddHistory(Stage::kLabels);
  EXPECT_EQ(ProgressStatus(info), "labelled");
  TakeInfo edited = FullRecord();
  edited.AddHistory(Stage::kStudioEdit);
  EXPECT_EQ(ProgressStatus(edited), "cleaned");
}

TEST(TakeInfo, FlagRunsRoundTripThroughATake) {
  Take take({"a", "b"}, 10, 60.0);
  for (std::int64_t f = 0; f < 10; ++f)
    for (int m = 0; m < 2; ++m) {
      take.Position(f, m) = Eigen::Vector3f(1, 2, 3);
      take.flags(f, m) = kMeasured;
    }
  for (std::int64_t f = 2; f < 5; ++f) take.flags(f, 0) = kFilled | kEdited;
  for (std::int64_t f = 5; f < 7; ++f) take.flags(f, 0) = kEdited;
  take.flags(9, 1) = kEdited;
  const std::vector<FlagRun> runs = FlagRunsOf(take);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0], (FlagRun{"a", 2, 3, kFilled | kEdited}));
  EXPECT_EQ(runs[1], (FlagRun{"a", 5, 2, kEdited}));
  EXPECT_EQ(runs[2], (FlagRun{"b", 9, 1, kEdited}));
  Take fresh = take;
  fresh.flags.setConstant(kMeasured);
  fresh.SetMissing(3, 0);  // a missing sample takes no flag
  EXPECT_EQ(ApplyFlagRuns(runs, fresh), 5);
  EXPECT_EQ(fresh.flags(2, 0), kFilled | kEdited);
  EXPECT_EQ(fresh.flags(3, 0), 0);
  EXPECT_EQ(fresh.flags(6, 0), kEdited);
  EXPECT_EQ(fresh.flags(9, 1), kEdited);
  // Unknown markers and rows past the take are skipped, not an error.
  EXPECT_EQ(ApplyFlagRuns({{"zz", 0, 3, kEdited}, {"b", 8, 100, kEdited}}, fresh), 1);
}

}  // namespace
}  // namespace facecap::core
