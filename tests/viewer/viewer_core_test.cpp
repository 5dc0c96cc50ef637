// The studio's document layer without widgets: sessions (version and corruption checks that never
// touch the session), takes and their saved flags, frame geometry, labels (boundary moves and
// atomic saves through the label file prep reads), waveforms, cleaning operations (prep's gap
// fill on a chosen range, delete, swap, save and reload), and the command line.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "prep/aligner_export.h"
#include "prep/pipeline.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/cleaning_ops.h"
#include "viewer/frame_geometry.h"
#include "viewer/label_document.h"
#include "viewer/marker_scene.h"
#include "viewer/session_document.h"
#include "viewer/studio_options.h"
#include "viewer/take_document.h"
#include "viewer/take_trim.h"
#include "viewer/waveform.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

// One simulated session for the whole suite (read-only tests copy it before changing it).
const fs::path& Session() {
  static TempDir dir;
  static const fs::path session = SimulateSession(dir / "session", 2, {Emotion::kNeutral, Emotion::kHappy});
  return session;
}

fs::path CopySession(const TempDir& dir) {
  fs::copy(Session(), dir / "copy", fs::copy_options::recursive);
  return dir / "copy";
}

// The first take (by id) whose take.json lists a gap of `marker` not touching the take's edges.
struct KnownGap {
  std::string take;
  std::string marker;
  std::int64_t first = 0, frames = 0;
};
std::optional<KnownGap> FindInteriorGap(const fs::path& session) {
  for (const auto& entry : fs::directory_iterator(session / "takes")) {
    const auto json = nlohmann::json::parse(ReadText(entry.path() / "take.json"));
    const std::int64_t total = json["frames"];
    for (const auto& gap : json["gaps"])
      if (gap["first_frame"].get<std::int64_t>() > 5 && gap["first_frame"].get<std::int64_t>() + gap["frames"].get<std::int64_t>() < total - 5)
        return KnownGap{entry.path().filename().string(), gap["marker"], gap["first_frame"], gap["frames"]};
  }
  return std::nullopt;
}

TEST(ViewerSession, OpensASimulatedSessionAndBuildsItsCatalog) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  ASSERT_FALSE(fs::exists(session / "catalog.sqlite"));
  auto document = SessionDocument::Open(session);
  EXPECT_TRUE(fs::exists(session / "catalog.sqlite"));
  const auto takes = document->Takes();
  ASSERT_EQ(takes.size(), 4u);
  EXPECT_EQ(takes[0].id, "s001-happy-1");
  EXPECT_EQ(takes[0].status, "recorded");
  EXPECT_GT(takes[0].duration_s, 1.0);
  EXPECT_TRUE(document->context().face_layout);
  EXPECT_EQ(document->context().layout.size(), 29);
}

TEST(ViewerSession, NewerVersionIsRefusedAndTheFolderIsUntouched) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  auto json = nlohmann::json::parse(ReadText(session / "session.json"));
  json["version"] = 7;
  WriteText(session / "session.json", json.dump(2));
  const std::string before = ReadText(session / "session.json");
  try {
    SessionDocument::Open(session);
    FAIL() << "a version-7 session opened";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("format version 7"), std::string::npos) << message;
    EXPECT_NE(message.find("newer"), std::string::npos) << message;
  }
  EXPECT_EQ(ReadText(session / "session.json"), before);
  EXPECT_FALSE(fs::exists(session / "catalog.sqlite"));
}

TEST(ViewerSession, CorruptSessionJsonNamesTheFileAndByte) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  WriteText(session / "session.json", "{\"name\": \"x\", \"marker_rate_hz\": ");
  try {
    SessionDocument::Open(session);
    FAIL() << "a truncated session.json opened";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("session.json"), std::string::npos) << error.what();
    EXPECT_TRUE(error.position().byte_offset.has_value());
  }
  EXPECT_FALSE(fs::exists(session / "catalog.sqlite"));
  EXPECT_THROW(SessionDocument::Open(dir / "nowhere"), IoError);
}

TEST(ViewerTake, LoadsMarkersHeadFrameAndRoles) {
  auto document = SessionDocument::Open(Session());
  const TakeData take = LoadTakeData(document->context(), "s001-neutral-1");
  EXPECT_EQ(take.lab.marker_count(), 29);
  EXPECT_EQ(take.frames(), take.info.frames);
  ASSERT_TRUE(take.HasHead()) << take.head_note;
  EXPECT_EQ(take.head_pose.rows(), take.frames());
  int references = 0;
  for (auto role : take.roles) references += role == core::MarkerRole::kReference;
  EXPECT_EQ(references, 4);
  // In the head frame the left ear sits on +x near the layout's neutral (75, 0, 0); the simulated
  // actor is scaled, so within 10 %.
  FramePoints points;
  ComputeFramePoints(take, 10, CoordinateFrame::kHead, points);
  EXPECT_EQ(points.coordinates, CoordinateFrame::kHead);
  const int left_ear = take.lab.FindMarker("LeftEar");
  ASSERT_GE(left_ear, 0);
  EXPECT_NEAR(points.positions[left_ear].x(), 75.0, 7.5);
  EXPECT_NEAR(points.positions[left_ear].y(), 0.0, 3.0);
  // Lab frame: the head axes are the frame's pose, and a marker is R·head + t.
  FramePoints lab;
  ComputeFramePoints(take, 10, CoordinateFrame::kLab, lab);
  ASSERT_TRUE(lab.pose_valid);
  const Eigen::Vector3d mapped = lab.head_in_view * points.positions[left_ear].cast<double>();
  EXPECT_LT((mapped - lab.positions[left_ear].cast<double>()).norm(), 1e-3);
}

TEST(ViewerTake, NewerTakeVersionAndCorruptMarkersAreClearErrors) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  auto document = SessionDocument::Open(session);
  const fs::path take_json = session / "takes" / "s001-happy-1" / "take.json";
  auto json = nlohmann::json::parse(ReadText(take_json));
  json["version"] = 2;
  WriteText(take_json, json.dump());
  try {
    LoadTakeData(document->context(), "s001-happy-1");
    FAIL();
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("newer"), std::string::npos) << error.what();
  }
  const fs::path c3d = session / "takes" / "s002-happy-1" / "markers.c3d";
  std::string bytes = ReadText(c3d);
  const std::int64_t frames = LoadTakeData(document->context(), "s002-happy-1").lab.frame_count();
  // A file that ends early opens with its complete frames (the C3D reader warns, issue 20) …
  bytes.resize(bytes.size() / 3);
  WriteText(c3d, bytes);
  const std::int64_t kept = LoadTakeData(document->context(), "s002-happy-1").lab.frame_count();
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, frames / 2);
  // … one cut inside its parameters is a clear error naming the file.
  bytes.resize(700);
  WriteText(c3d, bytes);
  try {
    LoadTakeData(document->context(), "s002-happy-1");
    FAIL();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("markers.c3d"), std::string::npos) << error.what();
  }
  EXPECT_EQ(ReadText(c3d).size(), bytes.size());  // nothing was rewritten
}

TEST(ViewerGeometry, StatesFollowFlagsAndMissingSamplesHide) {
  EXPECT_EQ(StateOf(core::kMeasured, true), MarkerState::kMeasured);
  EXPECT_EQ(StateOf(core::kFilled, true), MarkerState::kFilled);
  // A gap fill flags kFilled | kEdited: drawn as filled (orange), as docs/studio.md says.
  EXPECT_EQ(StateOf(core::kFilled | core::kEdited, true), MarkerState::kFilled);
  EXPECT_EQ(StateOf(core::kEdited, true), MarkerState::kEdited);
  EXPECT_EQ(StateOf(core::kInvalid, true), MarkerState::kInvalid);
  EXPECT_EQ(StateOf(core::kMeasured, false), MarkerState::kMissing);
  auto document = SessionDocument::Open(Session());
  const auto gap = FindInteriorGap(Session());
  ASSERT_TRUE(gap);
  const TakeData take = LoadTakeData(document->context(), gap->take);
  const int m = take.lab.FindMarker(gap->marker);
  FramePoints points;
  ComputeFramePoints(take, gap->first, CoordinateFrame::kLab, points);
  EXPECT_EQ(points.states[m], MarkerState::kMissing);
  const auto runs = MissingRuns(take.lab, m);
  EXPECT_TRUE(std::any_of(runs.begin(), runs.end(), [&](const SampleRun& r) { return r.first == gap->first && r.frames == gap->frames; }));
}

TEST(ViewerGeometry, FaceTrianglesCoverTheFaceButNotTheMouth) {
  auto document = SessionDocument::Open(Session());
  const TakeData take = LoadTakeData(document->context(), "s001-neutral-1", {.head_frame = false});
  const auto triangles = FaceTriangles(take, document->context().layout);
  EXPECT_GE(triangles.size(), 20u);
  const int upper = take.lab.FindMarker("UpperLipMid"), lower = take.lab.FindMarker("LowerLipMid");
  for (const auto& t : triangles) {
    const bool has_upper = std::count(t.begin(), t.end(), upper) > 0, has_lower = std::count(t.begin(), t.end(), lower) > 0;
    EXPECT_FALSE(has_upper && has_lower) << "a triangle spans the mouth";
    for (int m : t) EXPECT_EQ(take.roles[m], core::MarkerRole::kFacial);
  }
}

TEST(ViewerGeometry, EachCopyOfTheFaceGetsItsOwnSurface) {
  // A synthesised face beside its recording has every layout marker twice: two surfaces, the
  // second the first over the second copies, none mixing the two faces.
  auto document = SessionDocument::Open(Session());
  const TakeData take = LoadTakeData(document->context(), "s001-neutral-1", {.head_frame = false});
  const int n = take.lab.marker_count();
  std::vector<std::string> names = take.lab.marker_names;
  for (const auto& name : take.lab.marker_names) names.push_back("rec:" + name);
  TakeData doubled;
  doubled.lab = core::Take(names, 1, take.lab.rate_hz);
  doubled.roles = take.roles;
  doubled.roles.insert(doubled.roles.end(), take.roles.begin(), take.roles.end());
  doubled.layout_index = take.layout_index;
  doubled.layout_index.insert(doubled.layout_index.end(), take.layout_index.begin(), take.layout_index.end());
  const auto single = FaceTriangles(take, document->context().layout);
  const auto both = FaceTriangles(doubled, document->context().layout);
  ASSERT_GE(single.size(), 20u);
  ASSERT_EQ(both.size(), 2 * single.size());
  for (std::size_t t = 0; t < single.size(); ++t) {
    EXPECT_EQ(both[t], single[t]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(both[single.size() + t][k], single[t][k] + n);
  }
}

TEST(ViewerGeometry, TrailsFadeFromNearTheBackgroundToTheTrailColour) {
  // 30 points: the newest is the trail colour (0.8, 0.8, 0.85), the oldest a quarter of the way
  // from the background's middle (0.14, 0.155, 0.19), and the shade rises monotonically.
  EXPECT_EQ(viewer::TrailShade(29, 30, 0), 204);
  EXPECT_EQ(viewer::TrailShade(29, 30, 2), 217);
  EXPECT_EQ(viewer::TrailShade(0, 30, 0), static_cast<unsigned char>(std::lround(255 * (0.14 + 0.25 * 0.66))));
  EXPECT_EQ(viewer::TrailShade(0, 30, 1), static_cast<unsigned char>(std::lround(255 * (0.155 + 0.25 * 0.645))));
  for (std::size_t i = 1; i < 30; ++i) EXPECT_GE(viewer::TrailShade(i, 30, 1), viewer::TrailShade(i - 1, 30, 1)) << i;
  EXPECT_EQ(viewer::TrailShade(0, 1, 0), 204);  // a one-point path is "now"
}

TEST(ViewerLabels, SimulatedLabelsMapIntoTakeTimeAndBoundaryMovesAreSaved) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  auto document = SessionDocument::Open(session);
  const TakeData take = LoadTakeData(document->context(), "s001-happy-1", {.head_frame = false});
  std::string note;
  auto labels = TakeLabels::Load(document->context(), take, &note);
  ASSERT_TRUE(labels) << note;
  EXPECT_EQ(labels->source().path, session / "labels" / "session.TextGrid");
  // The simulator's truth sync: take time 0 is offset_s in the session recording.
  const auto sync = nlohmann::json::parse(ReadText(session / "truth" / "s001-happy-1" / "sync.json"));
  EXPECT_NEAR(labels->source().offset_s, sync["offset_s"].get<double>(), 1e-9);
  const auto tiers = labels->Tiers();
  ASSERT_GE(tiers.size(), 3u);
  EXPECT_EQ(tiers[0].name, "words");
  EXPECT_EQ(tiers[1].name, "phones");
  EXPECT_EQ(tiers.back().name, "visemes");
  EXPECT_FALSE(tiers.back().editable);
  // The take's words, in take time, lie inside the take.
  int words = 0;
  for (const auto& interval : tiers[0].intervals)
    if (!interval.label.empty()) {
      ++words;
      EXPECT_GT(interval.end_s, 0.0);
      EXPECT_LT(interval.start_s, take.lab.duration_s());
    }
  EXPECT_GE(words, 3);
  // Move a phone boundary by +12 ms and save: the file changes by exactly that (in file time).
  const auto& phones = tiers[1].intervals;
  int k = 0;
  while (k + 1 < static_cast<int>(phones.size()) && (phones[k].label.empty() || phones[k + 1].index != phones[k].index + 1)) ++k;
  ASSERT_LT(k + 1, static_cast<int>(phones.size()));
  const int file_index = phones[k].index;
  const double before_file = labels->annotation().FindTier("phones")->intervals[file_index].end_s;
  const double used = labels->MoveBoundary("phones", file_index, phones[k].end_s + 0.012);
  EXPECT_NEAR(used, phones[k].end_s + 0.012, 1e-9);
  labels->Save();
  const core::Annotation reread = io::ReadAnnotation(session / "labels" / "session.TextGrid");
  const auto& tier = reread.FindTier("phones")->intervals;
  EXPECT_NEAR(tier[file_index].end_s - before_file, 0.012 * labels->source().scale, 1e-6);
  EXPECT_NEAR(tier[file_index + 1].start_s, tier[file_index].end_s, 1e-9);
  // A move past the neighbour's end is clamped so no interval vanishes.
  const double clamped = labels->MoveBoundary("phones", file_index, 1e6);
  EXPECT_LT(clamped, labels->ToTake(labels->annotation().FindTier("phones")->intervals[file_index + 1].end_s));
  EXPECT_THROW(labels->MoveBoundary("nonexistent", 0, 0.0), Error);
  labels->SetLabel("phones", file_index, "X");
  EXPECT_EQ(labels->annotation().FindTier("phones")->intervals[file_index].label, "X");
}

// Labels from a forced aligner run on an aligner export (docs/aligner.md): its per-take TextGrids
// in take time, found through the export's manifest in the labels folder, with no sync needed.
TEST(ViewerLabels, AnAlignerExportsPerTakeOutputIsShownInTakeTime) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  prep::AlignerExportOptions options;
  options.out_dir = dir / "export";
  const prep::AlignerExportSummary exported = prep::ExportForAligner(session, options);
  // What MFA writes: <speaker>/<take-id>.TextGrid, the wav's time (the take's); here from the truth.
  fs::remove_all(session / "labels");
  fs::create_directories(session / "labels" / exported.speaker);
  fs::copy_file(exported.manifest, session / "labels" / prep::kAlignerManifestName);
  const std::string id = "s001-happy-1";
  const core::Annotation truth = io::ReadAnnotation(session / "truth" / id / "phones.TextGrid");
  io::WriteAnnotation(truth, session / "labels" / exported.speaker / (id + ".TextGrid"));

  auto document = SessionDocument::Open(session);
  const TakeData take = LoadTakeData(document->context(), id, {.head_frame = false});
  std::string note;
  auto labels = TakeLabels::Load(document->context(), take, &note);
  ASSERT_TRUE(labels) << note;
  EXPECT_EQ(labels->source().path, session / "labels" / exported.speaker / (id + ".TextGrid"));
  EXPECT_EQ(labels->source().offset_s, 0.0);  // take time, not the recording's
  EXPECT_NE(labels->source().origin.find("take time"), std::string::npos) << labels->source().origin;
  const auto* phones = truth.FindTier("phones");
  ASSERT_TRUE(phones);
  const auto tiers = labels->Tiers();
  ASSERT_GE(tiers.size(), 2u);
  ASSERT_EQ(tiers[1].name, "phones");
  ASSERT_FALSE(tiers[1].intervals.empty());
  for (const auto& interval : tiers[1].intervals)
    EXPECT_DOUBLE_EQ(interval.start_s, phones->intervals[static_cast<std::size_t>(interval.index)].start_s);
}

TEST(ViewerAudio, WaveformIsCutFromTheSessionRecording) {
  auto document = SessionDocument::Open(Session());
  const TakeData take = LoadTakeData(document->context(), "s001-neutral-1", {.head_frame = false});
  std::string note;
  const auto audio = LoadTakeAudio(document->context(), take, &note);
  ASSERT_TRUE(audio) << note;
  ASSERT_EQ(audio->channels.size(), 2u);
  EXPECT_EQ(audio->channels[0].name, "speech");
  EXPECT_EQ(audio->channels[1].name, "sync");
  // The sync channel pulses every frame: never flat over any 50 ms of the take.
  for (double t = 0.05; t < take.lab.duration_s() - 0.1; t += 0.25) {
    const auto [lo, hi] = audio->channels[1].Range(t, t + 0.05);
    EXPECT_GT(hi - lo, 0.05f) << "t=" << t;
  }
  const float samples[] = {0.f, 1.f, -1.f, 0.5f};
  const Envelope e = MakeEnvelope(samples, 4, 1, 4.0, 0.0, 2.0);
  ASSERT_EQ(e.min.size(), 2u);
  EXPECT_EQ(e.max[0], 1.f);
  EXPECT_EQ(e.min[1], -1.f);
}

TEST(ViewerCleaning, FillDeleteSwapAndSaveRoundTrip) {
  TempDir dir;
  const fs::path session = CopySession(dir);
  const auto gap = FindInteriorGap(session);
  ASSERT_TRUE(gap);
  auto document = SessionDocument::Open(session);
  TakeData take = LoadTakeData(document->context(), gap->take);
  const int m = take.lab.FindMarker(gap->marker);
  for (auto method : {prep::GapFillOptions::Method::kPchip, prep::GapFillOptions::Method::kCorrelation}) {
    const FillResult fill = ComputeFill(take, document->context(), m, gap->first - 3, gap->first + gap->frames + 3, method);
    EXPECT_EQ(fill.filled, gap->frames);
    EXPECT_EQ(fill.still_missing, 0);
    for (std::int64_t f = 0; f < fill.block.frames; ++f) {
      const std::int64_t row = fill.block.first + f;
      if (take.lab.IsPresent(row, m)) {
        EXPECT_EQ(fill.block.positions.row(f).segment<3>(0), take.lab.Position(row, m).transpose());
      } else {
        EXPECT_EQ(fill.block.flags(f, 0), core::kFilled | core::kEdited);
        EXPECT_TRUE(std::isfinite(fill.block.positions(f, 0)));
      }
    }
  }
  // A fill lands within a few mm of the neighbours (continuity at the gap's edges).
  const FillResult fill = ComputeFill(take, document->context(), m, gap->first, gap->first + gap->frames,
                                      prep::GapFillOptions::Method::kAuto);
  WriteBlock(fill.block, take.lab);
  take.UpdateHead(m, fill.block.first, fill.block.first + fill.block.frames);
  const float step = (take.lab.Position(gap->first, m) - take.lab.Position(gap->first - 1, m)).norm();
  EXPECT_LT(step, 3.0f);
  EXPECT_TRUE(take.head->IsPresent(gap->first, m));

  const int other = (m + 1) % take.lab.marker_count();
  const Eigen::Vector3f a = take.lab.Position(20, m), b = take.lab.Position(20, other);
  WriteBlock(ComputeSwap(take, m, other, 10, 30), take.lab);
  EXPECT_EQ(take.lab.Position(20, m), b);
  EXPECT_EQ(take.lab.Position(20, other), a);
  EXPECT_TRUE(take.lab.flags(20, m) & core::kEdited);
  WriteBlock(ComputeDelete(take, other, 40, 45), take.lab);
  EXPECT_FALSE(take.lab.IsPresent(42, other));
  EXPECT_THROW(ComputeDelete(take, other, 45, 40), Error);
  EXPECT_THROW(ComputeSwap(take, m, m, 1, 2), Error);

  SaveTakeEdits(take, {"fill", "swap", "delete"});
  const fs::path take_dir = session / "takes" / gap->take;
  EXPECT_TRUE(fs::exists(take_dir / "markers_original.c3d"));
  const TakeData reread = LoadTakeData(document->context(), gap->take, {.head_frame = false});
  EXPECT_EQ(reread.lab.flags(gap->first, m), core::kFilled | core::kEdited);
  EXPECT_TRUE(reread.lab.flags(20, m) & core::kEdited);
  EXPECT_FALSE(reread.lab.IsPresent(42, other));
  EXPECT_NEAR((reread.lab.Position(20, m) - b).norm(), 0.0f, 1e-3f);
  EXPECT_EQ(reread.info.history.back().stage, core::Stage::kStudioEdit);
  EXPECT_EQ(reread.info.history.back().details["edits"].size(), 3u);
  // The original file still has the gap.
  const core::Take original = io::ReadTake(take_dir / "markers_original.c3d");
  EXPECT_FALSE(original.IsPresent(gap->first, m));
}

// A take the recorder wrote carries a timecode without its rate (timecode_fps null): a trim counts
// it at 30 fps instead of failing on the null (it used to throw a raw JSON type error).
TEST(ViewerCleaning, TrimOfARecordedTakeWithATimecodeButNoRate) {
  core::TakeInfo info = core::TakeInfo::FromJsonText(
      R"({"take_id":"s001-happy-1","rate_hz":60,"frames":600,"capture_start_s":2.0,"timecode":"10:00:00:00",
          "timecode_fps":null,"dropped_frames":[5,130],"tracker_first_frame":900,"dropped_frame_count":2,
          "events":[{"time_s":0.5,"kind":"other","text":"early"},{"time_s":3.0,"kind":"other","text":"kept"}]})",
      "take.json");
  const core::TakeInfo trimmed = TrimTakeInfo(info, {120, 420}, 600, 60.0);
  EXPECT_EQ(trimmed.frames, 300);
  EXPECT_EQ(trimmed.first_frame, 121);
  EXPECT_DOUBLE_EQ(*trimmed.capture_start_s, 4.0);
  EXPECT_EQ(trimmed.timecode, "10:00:02:00");  // 2 s at the default 30 fps
  EXPECT_EQ(trimmed.dropped_frames, (std::vector<std::int64_t>{10}));
  ASSERT_TRUE(trimmed.recording);
  EXPECT_EQ(trimmed.recording->tracker_first_frame, 1020);
  EXPECT_EQ(trimmed.recording->dropped_frame_count, 1);
  ASSERT_EQ(trimmed.recording->events.size(), 1u);
  EXPECT_DOUBLE_EQ(trimmed.recording->events[0].time_s, 1.0);
  ASSERT_EQ(trimmed.history.size(), 1u);
  EXPECT_EQ(trimmed.history[0].stage, core::Stage::kStudioTrim);
  EXPECT_DOUBLE_EQ(TrimmedSeconds(trimmed), 2.0);
  // A first frame that is not a whole timecode frame is refused with the step that would work.
  try {
    TrimTakeInfo(info, {1, 420}, 600, 60.0);
    FAIL();
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("multiple of 2"), std::string::npos) << error.what();
  }
}

TEST(ViewerOptions, CommandLine) {
  int code = -1;
  auto options = ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--frame", "12", "--panel", "cleaning",
                                     "--screenshot", "/tmp/x.png", "--size", "800x600"},
                                    &code);
  ASSERT_TRUE(options);
  EXPECT_EQ(options->session, "/s");
  EXPECT_EQ(options->take, "t1");
  EXPECT_EQ(*options->frame, 12);
  EXPECT_EQ(options->panel, "cleaning");
  EXPECT_EQ(options->width, 800);
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--panel", "nope"}, &code));
  EXPECT_EQ(code, 2);
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "--take", "t1"}, &code));
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--take", "t", "--frame", "-3"}, &code));
}

}  // namespace
}  // namespace facecap::test
