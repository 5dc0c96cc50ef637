// Praat peer test: Praat itself must read the TextGrids facecap writes in every style, and
// facecap must read what Praat writes and reproduce its bytes.
#include "core/io/textgrid.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid_tiers.h"
#include "tests/praat_support.h"
#include "tests/test_support.h"

#include "tests/core/textgrid_test_support.h"

namespace facecap {
namespace {

using namespace textgrid_test;

// ---------------------------------------------------------------------------------------------
// Praat peer test: Praat itself must read what we write, and we must read what it writes.

TEST(TextGridPraatPeer, PraatReadsWhatWeWriteInEveryStyle) {
  if (!test::PraatOnPath()) GTEST_SKIP() << "praat is not on PATH (run.sh installs it); peer test skipped";
  test::TempDir dir;
  auto rng = test::Rng(7);
  int files = 0;
  for (int round = 0; round < 4; ++round) {
    Annotation grid = RandomGrid(rng, round % 2 == 0);
    // The report is line-based, so labels with line breaks are left to the other tests.
    for (LabelTier& tier : grid.tiers) {
      for (auto& interval : tier.intervals)
        if (interval.label.find('\n') != std::string::npos) interval.label = "nl";
      for (auto& point : tier.points)
        if (point.label.find('\n') != std::string::npos) point.label = "nl";
    }
    for (TextGridStyle style : kStyles) {
      const std::filesystem::path path = dir / ("peer" + std::to_string(files++) + ".TextGrid");
      io::WriteTextGrid(grid, path, style);
      SCOPED_TRACE(path.string() + "\n" + io::DecodeText(io::ReadFileBytes(path), "x"));
      std::string report;
      Annotation seen = test::PraatReads(path, &report);
      ASSERT_TRUE(io::StartsWith(report, "tiers ")) << report;
      ASSERT_EQ(seen.tiers.size(), grid.tiers.size()) << report;
      // The report has no domains; everything else must be exactly what we wrote.
      seen.start_s = grid.start_s, seen.end_s = grid.end_s;
      for (std::size_t t = 0; t < grid.tiers.size(); ++t)
        seen.tiers[t].start_s = grid.tiers[t].start_s, seen.tiers[t].end_s = grid.tiers[t].end_s;
      ExpectSame(grid, seen);
    }
  }
}

TEST(TextGridPraatPeer, WeReadWhatPraatWritesAndReproduceItsBytes) {
  if (!test::PraatOnPath()) GTEST_SKIP() << "praat is not on PATH (run.sh installs it); peer test skipped";
  test::TempDir dir;
  test::WriteText(dir / "write.praat", R"(form Write
    sentence dir
endform
Create TextGrid: 0, 2, "words phones bell odd", "bell"
Insert boundary: 4, 1e-5
Insert boundary: 4, 0.1 + 0.2
Insert boundary: 4, 1/3
Insert boundary: 4, 2 - 2^-52
Insert boundary: 1, 0.5
Insert boundary: 1, 1.25
Set interval text: 1, 2, "hello ""world"""
Insert point: 3, 0.75, "ding"
Insert boundary: 2, 0.8
Set interval text: 2, 1, "ɕø"
Save as text file: dir$ + "/long.TextGrid"
Save as short text file: dir$ + "/short.TextGrid"
Save as chronological text file: dir$ + "/chrono.TextGrid"
)");
  const std::string output = test::RunCommand("praat --run '" + (dir / "write.praat").string() + "' '" + dir.path().string() + "'").second;
  const std::pair<const char*, TextGridStyle> files[] = {
      {"long.TextGrid", TextGridStyle::kLong}, {"short.TextGrid", TextGridStyle::kShort}, {"chrono.TextGrid", TextGridStyle::kChronological}};
  Annotation first;
  for (const auto& [name, style] : files) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(std::filesystem::exists(dir / name)) << output;
    const std::string bytes = io::ReadFileBytes(dir / name);
    EXPECT_TRUE(io::StartsWith(bytes, "\xFE\xFF"));  // non-ASCII, so Praat chose UTF-16 BE
    const Annotation grid = io::ParseTextGrid(bytes, name);
    ASSERT_EQ(grid.tiers.size(), 4u);
    EXPECT_EQ(grid.end_s, 2.0);
    // Odd numbers exercise Praat's %.15g/%.16g/%.17g choice (checked by the byte comparison below).
    ASSERT_EQ(grid.tiers[3].intervals.size(), 5u);
    EXPECT_EQ(grid.tiers[3].intervals[1].start_s, 1e-5);
    EXPECT_EQ(grid.tiers[3].intervals[2].start_s, 0.1 + 0.2);
    EXPECT_EQ(grid.tiers[3].intervals[3].start_s, 1.0 / 3.0);
    EXPECT_EQ(grid.tiers[3].intervals[4].start_s, 2.0 - std::ldexp(1.0, -52));
    EXPECT_EQ(grid.tiers[0].name, "words");
    ASSERT_EQ(grid.tiers[0].intervals.size(), 3u);
    EXPECT_EQ(grid.tiers[0].intervals[1].start_s, 0.5);
    EXPECT_EQ(grid.tiers[0].intervals[1].end_s, 1.25);
    EXPECT_EQ(grid.tiers[0].intervals[1].label, "hello \"world\"");
    ASSERT_EQ(grid.tiers[1].intervals.size(), 2u);
    EXPECT_EQ(grid.tiers[1].intervals[0].label, "\xC9\x95\xC3\xB8");
    EXPECT_EQ(grid.tiers[2].kind, TierKind::kPoint);
    ASSERT_EQ(grid.tiers[2].points.size(), 1u);
    EXPECT_EQ(grid.tiers[2].points[0].time_s, 0.75);
    EXPECT_EQ(grid.tiers[2].points[0].label, "ding");
    EXPECT_EQ(io::SerializeTextGrid(grid, style), bytes);
    if (first.tiers.empty()) first = grid;
    else ExpectSame(first, grid);
  }
}

}  // namespace
}  // namespace facecap
