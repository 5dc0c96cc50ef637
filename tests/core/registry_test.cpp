// The format registry: content sniffing before extensions, kind checks, and clear errors for
// files nobody knows.
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/fap_file.h"
#include "core/io/registry.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

core::Take SmallTake() {
  core::Take take({"LEar", "UpperLip"}, 3, 60.0);
  for (std::int64_t f = 0; f < 3; ++f)
    for (int m = 0; m < 2; ++m) {
      take.Position(f, m) = Eigen::Vector3f(10.5f * m + f, -20.25f, 300.0f + f);
      take.residuals(f, m) = 0.5f;
      take.flags(f, m) = core::kMeasured;
    }
  return take;
}

core::Annotation SmallAnnotation() {
  core::Annotation annotation;
  annotation.end_s = 1.0;
  annotation.tiers.push_back({"phones", core::TierKind::kInterval, 0.0, 1.0,
                              {{0.0, 0.25, "h"}, {0.25, 0.5, "E"}, {0.5, 1.0, "j"}}, {}});
  return annotation;
}

// Writes `path` in its format, then checks that detection names `id` both under the proper name
// and under a misleading one (content wins over the extension).
void ExpectDetected(const std::filesystem::path& path, std::string_view id) {
  EXPECT_EQ(DetectFormat(path).id, id) << path;
  const auto misnamed = path.parent_path() / ("misnamed_" + path.filename().string() + ".dat");
  std::filesystem::copy_file(path, misnamed);
  EXPECT_EQ(DetectFormat(misnamed).id, id) << misnamed;
}

TEST(Registry, DetectsEveryFormatFromContent) {
  test::TempDir dir;
  const core::Take take = SmallTake();
  WriteTake(take, dir / "t.c3d");
  ExpectDetected(dir / "t.c3d", "c3d");
  WriteTake(take, dir / "t.tsv");
  ExpectDetected(dir / "t.tsv", "qtm-tsv");
  WriteTake(take, dir / "t.trc");
  ExpectDetected(dir / "t.trc", "trc");

  const core::Annotation labels = SmallAnnotation();
  WriteAnnotation(labels, dir / "l.TextGrid");
  ExpectDetected(dir / "l.TextGrid", "textgrid");
  WriteAnnotation(labels, dir / "l.json");
  ExpectDetected(dir / "l.json", "label-json");
  WriteAnnotation(labels, dir / "l.par");
  ExpectDetected(dir / "l.par", "bas-partitur");
  WriteAnnotation(labels, dir / "l.lab");
  ExpectDetected(dir / "l.lab", "htk");

  core::AudioTrack audio(2, 100, 16000);
  audio.samples.setZero();
  WriteAudio(audio, dir / "a.wav");
  ExpectDetected(dir / "a.wav", "audio");
  WriteAudio(audio, dir / "a.flac");
  ExpectDetected(dir / "a.flac", "audio");

  core::FapSequence faps(2, 25);
  faps.Set(0, 3, 10);
  WriteFap(faps, dir / "f.fap");
  ExpectDetected(dir / "f.fap", "fap");
}

TEST(Registry, ReadsBackThroughTheRegistry) {
  test::TempDir dir;
  const core::Take take = SmallTake();
  for (const char* name : {"t.c3d", "t.tsv", "t.trc"}) {
    WriteTake(take, dir / name);
    const core::Take back = ReadTake(dir / name);
    EXPECT_EQ(back.marker_names, take.marker_names) << name;
    ASSERT_EQ(back.frame_count(), 3) << name;
    EXPECT_EQ(back.rate_hz, 60.0) << name;
    EXPECT_EQ(back.Position(2, 1), take.Position(2, 1)) << name;
  }
  const core::Annotation labels = SmallAnnotation();
  for (const char* name : {"l.TextGrid", "l.json", "l.lab", "l.par"}) {
    WriteAnnotation(labels, dir / name);
    const core::Annotation back = ReadAnnotation(dir / name);
    const core::LabelTier* phones = back.FindTier("phones");
    ASSERT_NE(phones, nullptr) << name;
    ASSERT_EQ(phones->intervals.size(), 3u) << name;
    EXPECT_EQ(phones->intervals[1].label, "E") << name;
    EXPECT_NEAR(phones->intervals[1].start_s, 0.25, 1e-4) << name;
  }
}

TEST(Registry, KindMismatchAndUnknownFilesGiveClearErrors) {
  test::TempDir dir;
  WriteAnnotation(SmallAnnotation(), dir / "l.TextGrid");
  try {
    ReadTake(dir / "l.TextGrid");
    FAIL();
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("holds labels"), std::string::npos) << error.what();
  }
  test::WriteText(dir / "mystery.xyz", "nothing anyone knows\n");
  try {
    DetectFormat(dir / "mystery.xyz");
    FAIL();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("mystery.xyz"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find(".c3d"), std::string::npos);
  }
  try {
    WriteTake(SmallTake(), dir / "out.mp4");
    FAIL();
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(".trc"), std::string::npos) << error.what();
  }
  EXPECT_THROW(DetectFormat(dir / "absent.c3d"), IoError);
  EXPECT_EQ(FormatForWriting("x.C3D", DataKind::kMarkers).id, "c3d");
  EXPECT_THROW(FormatForWriting("x.c3d", DataKind::kLabels), Error);
}

}  // namespace
}  // namespace facecap::io
