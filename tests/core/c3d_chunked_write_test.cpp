// WriteC3d streams the data section a chunk of frames at a time (C3dWriteOptions::chunk_bytes):
// the file is byte for byte what SerializeC3d builds in memory, for chunks of one frame, of a few
// frames that do not divide the take, and of the whole take; a failed write leaves nothing behind.
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

core::Take RandomTake(std::uint64_t salt, std::int64_t frames, int markers) {
  auto rng = test::Rng(salt);
  std::normal_distribution<float> position(0.0f, 200.0f);
  std::bernoulli_distribution missing(0.05);
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("M" + std::to_string(m));
  core::Take take(names, frames, 120.0);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      if (missing(rng)) continue;
      for (int c = 0; c < 3; ++c) take.positions(f, 3 * m + c) = position(rng);
      take.residuals(f, m) = 0.5f;
      take.flags(f, m) = core::kMeasured;
    }
  core::AnalogChannel sync;
  sync.name = "sync";
  sync.unit = "V";
  sync.rate_hz = 480.0;
  for (std::int64_t s = 0; s < 4 * frames; ++s) sync.samples.push_back(std::sin(0.01f * static_cast<float>(s)));
  take.analog.push_back(sync);
  return take;
}

TEST(C3dChunkedWrite, TheFileIsWhatSerializeBuildsForAnyChunk) {
  const core::Take take = RandomTake(1, 1001, 5);
  const std::string whole = SerializeC3d(take);
  test::TempDir dir;
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{7 * 96 + 5}, std::size_t{32} << 20}) {
    C3dWriteOptions options;
    options.chunk_bytes = chunk;
    const auto path = dir / ("take-" + std::to_string(chunk) + ".c3d");
    WriteC3d(take, path, options);
    EXPECT_EQ(ReadFileBytes(path), whole) << "chunk " << chunk;
  }
  C3dWriteOptions int16;
  int16.storage = C3dWriteOptions::Storage::kInt16;
  int16.chunk_bytes = 1000;
  WriteC3d(take, dir / "int16.c3d", int16);
  EXPECT_EQ(ReadFileBytes(dir / "int16.c3d"), SerializeC3d(take, int16));
}

TEST(C3dChunkedWrite, ARefusedTakeLeavesNoFileAndNoTemporary) {
  core::Take take = RandomTake(2, 10, 2);
  take.rate_hz = 0;  // C3D needs a frame rate
  test::TempDir dir;
  EXPECT_THROW(WriteC3d(take, dir / "bad.c3d"), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  C3dWriteOptions options;
  options.chunk_bytes = 0;
  EXPECT_THROW(WriteC3d(RandomTake(3, 10, 2), dir / "bad.c3d", options), OptionsError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace facecap::io
