// The gap filler on real recordings from ../shared/data/real (full-body and gait markers written by
// Vicon, Motion Analysis and Qualisys software): gaps cut where the file has the marker, filled by
// the new filler, PCHIP and the plain PCA baseline (tests/prep/gap_fill_measure.h). Skips when the
// real-data folder is absent.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "core/io/registry.h"
#include "tests/prep/gap_fill_measure.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

using Eigen::Index;

// Up to `markers` markers with the most samples, `trials` cuts each per length that fits.
Measurement MeasureFile(const core::Take& take, int markers, int trials, std::uint64_t salt) {
  Measurement m;
  std::mt19937_64 rng = Rng(salt);
  Eigen::MatrixXd truth = take.positions.cast<double>();
  std::vector<std::pair<Index, int>> presence;
  for (int j = 0; j < take.marker_count(); ++j) {
    Index n = 0;
    for (Index f = 0; f < take.frame_count(); ++f) n += take.IsPresent(f, j) ? 1 : 0;
    presence.emplace_back(-n, j);
  }
  std::sort(presence.begin(), presence.end());
  prep::GapFillOptions options;
  options.max_gap_s = 2.5;
  for (int i = 0; i < std::min<int>(markers, take.marker_count()); ++i) {
    const int marker = presence[static_cast<std::size_t>(i)].second;
    for (double seconds : {0.1, 0.25, 0.5, 1.0, 2.0}) {
      const auto count = static_cast<Index>(std::lround(seconds * take.rate_hz));
      if (count < 2 || 2 * count > take.frame_count()) continue;  // a gap longer than half the take says nothing
      const auto starts = CleanStarts(take, marker, count, 4);
      if (starts.empty()) continue;
      for (int t = 0; t < trials; ++t) {
        const Index first = starts[std::uniform_int_distribution<std::size_t>(0, starts.size() - 1)(rng)];
        core::Take damaged = take;
        for (Index f = first; f < first + count; ++f) damaged.SetMissing(f, marker);
        RunTrial(damaged, truth, marker, first, count, seconds, options, m);
      }
    }
  }
  return m;
}

struct RealFile {
  const char* path;
  const char* what;
};

TEST(GapFillReal, ViconMotionAnalysisAndQualisysTakes) {
  const auto root = RealDataDir();
  if (!root) GTEST_SKIP() << "real third-party data not found: set FACECAP_REAL_DATA";
  const RealFile files[] = {
      {"c3d/c3d.org/sample01/Eb015pr.c3d", "Vicon (c3d.org sample01): 26 markers, 50 Hz, 9 s"},
      {"trc/Gait.trc", "Motion Analysis gait: 66 markers, 100 Hz, 4.9 s"},
      {"trc/ballet_reduced.trc", "Motion Analysis ballet: 41 markers, 30 Hz, 3.3 s"},
      {"c3d/qtm/Qualisys.c3d", "Qualisys QTM: 55 markers, 200 Hz, 1.7 s"},
  };
  int measured = 0;
  std::uint64_t salt = 200;
  for (const RealFile& file : files) {
    const auto path = *root / file.path;
    if (!std::filesystem::exists(path)) continue;
    const core::Take take = io::ReadTake(path);
    const Measurement m = MeasureFile(take, 12, 2, ++salt);
    PrintTable(std::string(file.path) + " — " + file.what, m);
    ++measured;
    EXPECT_GT(m.trials, 20) << file.path;
    // The choice never takes a method that did worse than PCHIP on the take's own validation gaps.
    EXPECT_EQ(m.validation_violations, 0) << file.path;
    // And on these body takes it beats PCHIP wherever a model has something to add (from 0.25 s).
    for (const auto& [key, stats] : m.table)
      if (key.second == FillKind::kNew && key.first >= 0.25) {
        EXPECT_LT(stats.Rmse(), m.table.at({key.first, FillKind::kPchip}).Rmse()) << file.path << " " << key.first << " s";
      }
  }
  if (measured == 0) GTEST_SKIP() << "none of the real takes found under " << root->string();
}

}  // namespace
}  // namespace facecap::test
