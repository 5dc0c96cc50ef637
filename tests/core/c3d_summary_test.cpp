// SummariseC3d (what `facecap info` reads, issue 20): a C3D described without decoding its samples
// must say what the full read says — frames, present samples per marker, names, rates, analog
// channels, events, warnings, repairs, truncation — on written takes with missing samples in both
// storages, a file large enough to be counted on every core, a truncated file, and every real C3D
// file the tests can reach.
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

// Present samples per marker counted from a decoded take.
std::vector<std::int64_t> PresentPerMarker(const core::Take& take) {
  std::vector<std::int64_t> present(static_cast<std::size_t>(take.marker_count()), 0);
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < take.marker_count(); ++m) present[static_cast<std::size_t>(m)] += take.IsPresent(f, m);
  return present;
}

void ExpectSummaryAgrees(const std::filesystem::path& path) {
  SCOPED_TRACE(path.string());
  const C3dReadResult full = ReadC3dWithRepairs(path);
  const C3dSummary summary = SummariseC3d(path);
  const core::Take& shape = summary.read.take;
  EXPECT_EQ(summary.samples.frames, full.take.frame_count());
  EXPECT_EQ(summary.samples.present_per_marker, PresentPerMarker(full.take));
  EXPECT_DOUBLE_EQ(summary.samples.PresentFraction(), full.take.PresentFraction());
  EXPECT_EQ(shape.frame_count(), 0);  // no samples held
  EXPECT_EQ(shape.marker_names, full.take.marker_names);
  EXPECT_EQ(shape.rate_hz, full.take.rate_hz);
  EXPECT_EQ(shape.first_frame, full.take.first_frame);
  ASSERT_EQ(shape.analog.size(), full.take.analog.size());
  for (std::size_t c = 0; c < shape.analog.size(); ++c) {
    EXPECT_EQ(shape.analog[c].name, full.take.analog[c].name);
    EXPECT_EQ(shape.analog[c].rate_hz, full.take.analog[c].rate_hz);
    EXPECT_TRUE(shape.analog[c].samples.empty());
  }
  ASSERT_EQ(shape.events.size(), full.take.events.size());
  for (std::size_t e = 0; e < shape.events.size(); ++e) EXPECT_EQ(shape.events[e].time_s, full.take.events[e].time_s);
  EXPECT_EQ(shape.metadata, full.take.metadata);
  EXPECT_EQ(summary.read.warnings, full.warnings);
  EXPECT_EQ(summary.read.repairs, full.repairs);
  EXPECT_EQ(summary.read.truncated, full.truncated);
}

// A seeded take: `markers` markers over `frames` frames, about 7 % of the samples missing (in runs),
// one marker never seen, 2 analog channels at 4 samples a frame, two events.
core::Take SeededTake(std::int64_t frames, int markers, std::uint64_t seed) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("m" + std::to_string(m));
  core::Take take(names, frames, 100.0);
  auto rng = test::Rng(seed);
  std::uniform_real_distribution<float> position(-500.0f, 500.0f);
  std::bernoulli_distribution gap_starts(0.01);
  std::uniform_int_distribution<int> gap_length(1, 12);
  for (int m = 0; m < markers; ++m) {
    int missing_for = 0;
    for (std::int64_t f = 0; f < frames; ++f) {
      if (missing_for == 0 && gap_starts(rng)) missing_for = gap_length(rng);
      if (m == markers - 1 || missing_for > 0) {
        missing_for = std::max(0, missing_for - 1);
        continue;  // stays missing
      }
      take.Position(f, m) = Eigen::Vector3f(position(rng), position(rng), position(rng));
      take.residuals(f, m) = 0.5f;
      take.flags(f, m) = core::kMeasured;
    }
  }
  for (int c = 0; c < 2; ++c) {
    core::AnalogChannel channel;
    channel.name = "force " + std::to_string(c);
    channel.rate_hz = 400.0;
    channel.samples.resize(static_cast<std::size_t>(frames) * 4);
    for (float& sample : channel.samples) sample = position(rng);
    take.analog.push_back(std::move(channel));
  }
  take.events.push_back({"start", 0.1, "General", ""});
  take.events.push_back({"end", static_cast<double>(frames - 2) / 100.0, "General", ""});
  return take;
}

TEST(C3dSummary, AgreesWithTheFullReadInBothStorages) {
  const test::TempDir dir;
  const core::Take take = SeededTake(1500, 9, 41);
  for (const auto storage : {C3dWriteOptions::Storage::kFloat, C3dWriteOptions::Storage::kInt16}) {
    C3dWriteOptions options;
    options.storage = storage;
    const auto path = dir / (storage == C3dWriteOptions::Storage::kFloat ? "float.c3d" : "int16.c3d");
    WriteC3d(take, path, options);
    ExpectSummaryAgrees(path);
    const C3dSummary summary = SummariseC3d(path);
    // And against the take that was written: the last marker never present, the others in part.
    EXPECT_EQ(summary.samples.present_per_marker.back(), 0);
    EXPECT_EQ(summary.samples.present_per_marker, PresentPerMarker(take));
  }
}

// Above 64 MB the samples are counted on every core in pieces of the mapped file: the per-thread
// counts must add up exactly, whatever the split.
TEST(C3dSummary, ALargeFileIsCountedExactlyOnEveryCore) {
  const test::TempDir dir;
  const core::Take take = SeededTake(36000, 120, 42);  // 36 000 × (120 × 16 + 8 × 4) bytes ≈ 70 MB
  WriteC3d(take, dir / "large.c3d");
  ASSERT_GT(std::filesystem::file_size(dir / "large.c3d"), std::uintmax_t{64} << 20);
  const C3dSummary summary = SummariseC3d(dir / "large.c3d");
  EXPECT_EQ(summary.samples.frames, 36000);
  EXPECT_EQ(summary.samples.present_per_marker, PresentPerMarker(take));
  EXPECT_NEAR(summary.samples.PresentFraction(), take.PresentFraction(), 1e-15);
}

// A file cut inside a frame: the summary counts the complete frames and says truncated, as the read.
TEST(C3dSummary, TruncatedFileIsCountedToItsLastCompleteFrame) {
  const test::TempDir dir;
  WriteC3d(SeededTake(400, 5, 43), dir / "whole.c3d");
  std::string bytes = test::ReadText(dir / "whole.c3d");
  const std::size_t frame_bytes = 4 * (4 * 5 + 2 * 4);
  const std::size_t data_block = static_cast<std::uint8_t>(bytes[16]) | (static_cast<std::uint8_t>(bytes[17]) << 8);
  const std::size_t data_start = 512 * (data_block - 1);  // header word 9
  bytes.resize(data_start + 250 * frame_bytes + frame_bytes / 3);
  test::WriteText(dir / "cut.c3d", bytes);
  ExpectSummaryAgrees(dir / "cut.c3d");
  const C3dSummary summary = SummariseC3d(dir / "cut.c3d");
  EXPECT_TRUE(summary.read.truncated);
  EXPECT_EQ(summary.samples.frames, 250);
}

TEST(C3dSummary, AgreesOnEveryRealFile) {
  const auto root = test::RealDataDir();
  if (!root) GTEST_SKIP() << "no real data (../shared/data/real)";
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(*root / "c3d")) {
    if (entry.path().extension() != ".c3d" && entry.path().extension() != ".C3D") continue;
    std::string refusal;
    try {
      ReadC3dWithRepairs(entry.path());
    } catch (const Error& error) {
      refusal = error.what();  // the broken set: the summary must refuse it in the same words
    }
    if (refusal.empty()) {
      ExpectSummaryAgrees(entry.path());
      ++files;
      continue;
    }
    try {
      SummariseC3d(entry.path());
      ADD_FAILURE() << entry.path() << " summarised, but the full read refuses it: " << refusal;
    } catch (const Error& error) {
      EXPECT_EQ(error.what(), refusal);
    }
  }
  EXPECT_GE(files, 15);
}

}  // namespace
}  // namespace facecap::io
