// Round trips across marker formats through the registry, the way users convert files:
// C3D → TRC → C3D and TSV → C3D keep what the target format can hold. The TRC route is also the
// second, independent reading path for the C3D files facecap writes.
#include <random>

#include <gtest/gtest.h>

#include "core/io/c3d.h"
#include "core/io/qtm_tsv.h"
#include "core/io/registry.h"
#include "core/io/trc.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

// Face-sized coordinates with gaps, residuals and an analog channel; seeded.
core::Take RandomTake(std::uint64_t salt, std::int64_t frames = 240, int markers = 29) {
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> coordinate(-150.0f, 150.0f);
  std::uniform_real_distribution<float> residual(0.05f, 2.0f);
  std::bernoulli_distribution gap(0.03);
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("M" + std::to_string(m + 1));
  core::Take take(names, frames, 60.0);
  take.first_frame = 17;
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      if (gap(rng)) continue;
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), 1000.0f + coordinate(rng));
      take.residuals(f, m) = residual(rng);
      take.flags(f, m) = core::kMeasured;
    }
  return take;
}

void ExpectSamePositions(const core::Take& expected, const core::Take& actual, float tolerance) {
  ASSERT_EQ(actual.marker_names, expected.marker_names);
  ASSERT_EQ(actual.frame_count(), expected.frame_count());
  EXPECT_EQ(actual.first_frame, expected.first_frame);
  EXPECT_DOUBLE_EQ(actual.rate_hz, expected.rate_hz);
  for (std::int64_t f = 0; f < expected.frame_count(); ++f)
    for (int m = 0; m < expected.marker_count(); ++m) {
      ASSERT_EQ(actual.IsPresent(f, m), expected.IsPresent(f, m)) << "frame " << f << " marker " << m;
      if (!expected.IsPresent(f, m)) continue;
      for (int axis = 0; axis < 3; ++axis)
        ASSERT_NEAR(actual.Position(f, m)[axis], expected.Position(f, m)[axis], tolerance)
            << "frame " << f << " marker " << m << " axis " << axis;
    }
}

TEST(RoundTrip, C3dToTrcToC3dIsExact) {
  const core::Take take = RandomTake(1);
  test::TempDir dir;
  WriteTake(take, dir / "a.c3d");
  const core::Take from_c3d = ReadTake(dir / "a.c3d");
  ExpectSamePositions(take, from_c3d, 0.0f);
  WriteTake(from_c3d, dir / "b.trc");
  const core::Take from_trc = ReadTake(dir / "b.trc");
  ExpectSamePositions(take, from_trc, 0.0f);
  WriteTake(from_trc, dir / "c.c3d");
  ExpectSamePositions(take, ReadTake(dir / "c.c3d"), 0.0f);
}

TEST(RoundTrip, Int16C3dThroughTrcStaysWithinQuantisation) {
  const core::Take take = RandomTake(2);
  C3dWriteOptions options;
  options.storage = C3dWriteOptions::Storage::kInt16;
  options.point_scale = 0.05;
  test::TempDir dir;
  WriteC3d(take, dir / "a.c3d", options);
  const core::Take from_c3d = ReadTake(dir / "a.c3d");
  ExpectSamePositions(take, from_c3d, 0.025f + 1e-4f);
  WriteTake(from_c3d, dir / "b.trc");
  ExpectSamePositions(from_c3d, ReadTake(dir / "b.trc"), 0.0f);
}

TEST(RoundTrip, TsvToC3dKeepsPositionsAndAnalog) {
  core::Take take = RandomTake(3, 120, 10);
  core::AnalogChannel channel{"Sync", "V", "", 600.0, {}, 1.0, 0.0};
  auto rng = test::Rng(4);
  std::uniform_real_distribution<float> volts(-5.0f, 5.0f);
  for (int s = 0; s < 1200; ++s) channel.samples.push_back(volts(rng));
  take.analog.push_back(channel);
  test::TempDir dir;
  WriteTake(take, dir / "take.tsv");
  ASSERT_TRUE(std::filesystem::exists(dir / "take_a.tsv"));
  const core::Take from_tsv = ReadTake(dir / "take.tsv");
  ExpectSamePositions(take, from_tsv, 0.0f);
  WriteTake(from_tsv, dir / "take.c3d");
  const core::Take from_c3d = ReadTake(dir / "take.c3d");
  ExpectSamePositions(take, from_c3d, 0.0f);
  ASSERT_EQ(from_c3d.analog.size(), 1u);
  EXPECT_EQ(from_c3d.analog[0].name, "Sync");
  EXPECT_DOUBLE_EQ(from_c3d.analog[0].rate_hz, 600.0);
  ASSERT_EQ(from_c3d.analog[0].samples.size(), 1200u);
  for (int s = 0; s < 1200; ++s) ASSERT_EQ(from_c3d.analog[0].samples[s], channel.samples[s]) << s;
}

TEST(RoundTrip, RealC3dThroughTrcAgreesWithTheC3dReader) {
  FACECAP_REAL_FILE(path, "c3d/c3d.org/sample01/Eb015pr.c3d");
  const core::Take original = ReadC3d(path);
  test::TempDir dir;
  WriteTrc(original, dir / "eb015.trc");
  const core::Take via_trc = ReadTrc(dir / "eb015.trc");
  ExpectSamePositions(original, via_trc, 0.0f);
  WriteC3d(via_trc, dir / "eb015.c3d");
  ExpectSamePositions(original, ReadC3d(dir / "eb015.c3d"), 0.0f);
}

}  // namespace
}  // namespace facecap::io
