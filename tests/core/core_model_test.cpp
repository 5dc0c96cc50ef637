// The data model: Take storage and sample state, marker layouts, session info, annotations, FAP
// sequences, errors, options and job control.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/annotation.h"
#include "core/error.h"
#include "core/fap_sequence.h"
#include "core/marker_layout.h"
#include "core/options.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/take.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

TEST(Take, StartsAllMissingWithContiguousFrames) {
  Take take({"a", "b", "c"}, 4, 60.0);
  EXPECT_EQ(take.frame_count(), 4);
  EXPECT_EQ(take.marker_count(), 3);
  EXPECT_DOUBLE_EQ(take.duration_s(), 4.0 / 60.0);
  EXPECT_EQ(take.positions.cols(), 9);
  for (std::int64_t f = 0; f < 4; ++f)
    for (int m = 0; m < 3; ++m) {
      EXPECT_FALSE(take.IsPresent(f, m));
      EXPECT_EQ(take.residuals(f, m), -1.0f);
      EXPECT_EQ(take.flags(f, m), 0);
    }
  // One frame is one contiguous run of x y z per marker (what every file format stores).
  take.Position(2, 1) = Eigen::Vector3f(1, 2, 3);
  const float* row = take.positions.row(2).data();
  EXPECT_EQ(row[3], 1.0f);
  EXPECT_EQ(row[4], 2.0f);
  EXPECT_EQ(row[5], 3.0f);
  EXPECT_TRUE(take.IsPresent(2, 1));
}

TEST(Take, ResizeKeepsRowsAndAddsMissing) {
  auto rng = test::Rng(1);
  std::uniform_real_distribution<float> value(-500, 500);
  Take take({"a", "b"}, 3, 100.0);
  for (std::int64_t f = 0; f < 3; ++f)
    for (int m = 0; m < 2; ++m) {
      take.Position(f, m) = Eigen::Vector3f(value(rng), value(rng), value(rng));
      take.flags(f, m) = kMeasured;
      take.residuals(f, m) = 0.5f;
    }
  const PointMatrix before = take.positions;
  take.ResizeFrames(5);
  EXPECT_EQ(take.frame_count(), 5);
  EXPECT_TRUE((take.positions.topRows(3).array() == before.array()).all());
  EXPECT_FALSE(take.IsPresent(3, 0));
  EXPECT_FALSE(take.IsPresent(4, 1));
  EXPECT_EQ(take.flags(4, 1), 0);
  EXPECT_EQ(take.flags(2, 1), kMeasured);
  take.ResizeFrames(2);
  EXPECT_EQ(take.frame_count(), 2);
  EXPECT_EQ(take.residuals.rows(), 2);
  EXPECT_EQ(take.Position(1, 1), before.row(1).segment<3>(3).transpose());
}

TEST(Take, SetMissingClearsEveryPerSampleArray) {
  Take take({"a"}, 1, 60.0);
  take.Position(0, 0) = Eigen::Vector3f(1, 1, 1);
  take.residuals(0, 0) = 0.3f;
  take.camera_masks(0, 0) = 0x15;
  take.flags(0, 0) = kMeasured | kEdited;
  take.SetMissing(0, 0);
  EXPECT_TRUE(std::isnan(take.positions(0, 0)));
  EXPECT_TRUE(std::isnan(take.positions(0, 2)));
  EXPECT_EQ(take.residuals(0, 0), -1.0f);
  EXPECT_EQ(take.camera_masks(0, 0), 0);
  EXPECT_EQ(take.flags(0, 0), 0);
}

TEST(Take, PresentFractionAndFindMarker) {
  Take take({"lip", "chin", "ear"}, 10, 60.0);
  for (std::int64_t f = 0; f < 10; ++f) take.Position(f, 0).setZero();
  for (std::int64_t f = 0; f < 5; ++f) take.Position(f, 2).setZero();
  EXPECT_DOUBLE_EQ(take.PresentFraction(), 15.0 / 30.0);
  EXPECT_EQ(take.FindMarker("chin"), 1);
  EXPECT_EQ(take.FindMarker("Chin"), -1);
  EXPECT_DOUBLE_EQ(Take().PresentFraction(), 0.0);
}

constexpr const char* kLayoutJson = R"({
  "name": "test",
  "markers": [
    {"name": "LEar", "role": "reference", "neutral_mm": [75, 0, -90]},
    {"name": "UpperLip", "feature_point": "8.1", "role": "facial", "neutral_mm": [0, -40, 10]},
    {"name": "Chin", "feature_point": "2.1", "role": "facial"},
    {"name": "Prop", "description": "on the table"}
  ]})";

TEST(MarkerLayout, LoadsRolesFeaturePointsAndNeutralPositions) {
  const MarkerLayout layout = MarkerLayout::FromJsonText(kLayoutJson, "layout.json");
  ASSERT_EQ(layout.size(), 4);
  EXPECT_EQ(layout.name, "test");
  EXPECT_EQ(layout.Find("Chin"), 2);
  EXPECT_EQ(layout.FindFeaturePoint("8.1"), 1);
  EXPECT_EQ(layout.FindFeaturePoint("9.9"), -1);
  EXPECT_EQ(layout.IndicesWithRole(MarkerRole::kReference), std::vector<int>{0});
  EXPECT_EQ(layout.IndicesWithRole(MarkerRole::kFacial), (std::vector<int>{1, 2}));
  EXPECT_EQ(layout.markers[3].role, MarkerRole::kOther);
  ASSERT_TRUE(layout.markers[0].neutral_mm.has_value());
  EXPECT_EQ(*layout.markers[0].neutral_mm, Eigen::Vector3d(75, 0, -90));
  EXPECT_FALSE(layout.markers[2].neutral_mm.has_value());
  EXPECT_EQ(layout.markers[3].description, "on the table");

  const MarkerLayout again = MarkerLayout::FromJsonText(layout.ToJsonText(), "again.json");
  EXPECT_EQ(again.Names(), layout.Names());
  EXPECT_EQ(again.markers[1].feature_point, "8.1");
  EXPECT_EQ(*again.markers[1].neutral_mm, Eigen::Vector3d(0, -40, 10));
}

void ExpectLayoutError(const std::string& json, const std::string& needle) {
  try {
    MarkerLayout::FromJsonText(json, "bad_layout.json");
    FAIL() << "accepted: " << json;
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("bad_layout.json"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
  }
}

TEST(MarkerLayout, RejectsBadFilesNamingTheEntry) {
  ExpectLayoutError("{\"markers\": [", "byte");
  ExpectLayoutError("[]", "\"markers\" array");
  ExpectLayoutError(R"({"markers": [{"name": "a"}, {"name": "a"}]})", "markers[1].name \"a\" to be unique");
  ExpectLayoutError(R"({"markers": [{"name": "a", "role": "nose"}]})", "markers[0].role");
  ExpectLayoutError(R"({"markers": [{"name": "a", "neutral_mm": [1, 2]}]})", "neutral_mm");
  ExpectLayoutError(R"({"markers": [{"name": "a", "feature_point": 8.1}]})", "marker layout");
  ExpectLayoutError(R"({"markers": [{"name": ""}]})", "non-empty");
}

TEST(SessionInfo, RoundTripsAndKeepsUnknownKeys) {
  SessionInfo info;
  info.name = "actor01";
  info.date = "2026-12-12";
  info.actor = "A1";
  info.tracker = "Qualisys QTM";
  info.marker_rate_hz = 120;
  info.audio_rate_hz = 44100;
  info.sync_channel = 1;
  info.emotions = {"neutral", "happy"};
  info.extra["room"] = "studio B";
  test::TempDir dir;
  info.Save(dir / "session.json");
  const SessionInfo loaded = SessionInfo::Load(dir / "session.json");
  EXPECT_EQ(loaded.name, "actor01");
  EXPECT_EQ(loaded.date, "2026-12-12");
  EXPECT_EQ(loaded.marker_rate_hz, 120);
  EXPECT_EQ(loaded.audio_rate_hz, 44100);
  EXPECT_EQ(loaded.emotions, info.emotions);
  EXPECT_EQ(loaded.extra.at("room"), "studio B");
  EXPECT_EQ(loaded.extra.count("format"), 0u);
}

TEST(SessionInfo, CheckNamesTheFieldAndRule) {
  SessionInfo info;
  info.marker_rate_hz = -60;
  try {
    info.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_STREQ(error.what(), "session.marker_rate_hz = -60 must be > 0");
  }
  info.marker_rate_hz = 60;
  info.sync_channel = 0;
  EXPECT_THROW(info.Check(), OptionsError);
  EXPECT_THROW(SessionInfo::FromJsonText(R"({"sync_channel": 0})", "s.json"), FormatError);
  EXPECT_THROW(SessionInfo::FromJsonText(R"({"marker_rate_hz": "fast"})", "s.json"), FormatError);
}

TEST(Annotation, FindsTiersByExactName) {
  Annotation annotation;
  annotation.tiers.push_back({"words", TierKind::kInterval, 0, 1, {{0, 1, "hej"}}, {}});
  annotation.tiers.push_back({"events", TierKind::kPoint, 0, 1, {}, {{0.5, "click"}, {0.7, "x"}}});
  ASSERT_NE(annotation.FindTier("events"), nullptr);
  EXPECT_EQ(annotation.FindTier("events")->size(), 2u);
  EXPECT_EQ(annotation.FindTier("words")->size(), 1u);
  EXPECT_EQ(annotation.FindTier("phones"), nullptr);
  EXPECT_STREQ(ToString(TierKind::kPoint), "point");
}

TEST(FapSequence, SetMarksTheFapSent) {
  FapSequence faps(3, 25.0);
  EXPECT_EQ(faps.frame_count(), 3);
  EXPECT_FALSE(faps.IsSent(1, 3));
  faps.Set(1, 3, 120.0);
  EXPECT_TRUE(faps.IsSent(1, 3));
  EXPECT_EQ(faps.Value(1, 3), 120.0);
  EXPECT_EQ(faps.values(1, 2), 120.0);  // column j is FAP j+1
  EXPECT_FALSE(faps.IsSent(0, 3));
}

TEST(Errors, FormatErrorNamesFileAndPosition) {
  const FormatError at_byte = FormatError::AtByte("take.c3d", 1536, "a parameter record");
  EXPECT_STREQ(at_byte.what(), "take.c3d at byte 1536: a parameter record");
  EXPECT_EQ(at_byte.path(), "take.c3d");
  EXPECT_EQ(*at_byte.position().byte_offset, 1536u);
  const FormatError at_line = FormatError::AtLine("a.tsv", 12, "6 fields");
  EXPECT_STREQ(at_line.what(), "a.tsv:12: 6 fields");
  EXPECT_EQ(at_line.detail(), "6 fields");
  EXPECT_STREQ(FormatError("", {}, "x").what(), "<memory>: x");
}

TEST(Options, CheckOptionFormatsOwnerFieldValueRule) {
  EXPECT_NO_THROW(CheckOption(true, "gaps", "max_gap_s", -1.0, "must be >= 0"));
  try {
    CheckOption(false, "gaps", "max_gap_s", -1.5, "must be >= 0");
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_STREQ(error.what(), "gaps.max_gap_s = -1.5 must be >= 0");
  }
}

TEST(JobControl, ReportsProgressAndCancels) {
  JobControl job;
  std::vector<double> fractions;
  job.progress = [&](const ProgressEvent& event) {
    EXPECT_EQ(event.stage, "read");
    fractions.push_back(event.fraction);
  };
  job.Report("read", 0.25);
  job.Report("read", 1.0);
  EXPECT_EQ(fractions, (std::vector<double>{0.25, 1.0}));
  EXPECT_NO_THROW(job.ThrowIfCancelled());
  CancelToken shared = job.cancel;  // a copy shares the flag, as a UI's does
  shared.Cancel();
  EXPECT_THROW(job.ThrowIfCancelled(), CancelledError);
}

}  // namespace
}  // namespace facecap::core
