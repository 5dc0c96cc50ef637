// The gap filler measured against PCHIP and a plain PCA baseline (tests/prep/gap_fill_measure.h)
// on the simulated actor's face: gaps of 0.1–2 s cut where the noise-free truth is known, on clean
// takes, on takes with dropped frames (every marker missing for one sample) and with other
// markers' gaps inside the window (missing donors). The table goes to docs/gap-filling.md.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "core/io/c3d.h"
#include "tests/prep/gap_fill_measure.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using Eigen::Index;

struct FaceTake {
  core::Take head;        // head frame: truth + N(0, 0.2 mm) where the tracker saw the marker
  Eigen::MatrixXd truth;  // noise-free head-frame truth
};

const std::vector<std::string> kFacial = {"UpperLipMid", "LowerLipMid", "LipCornerLeft", "LipCornerRight",
                                          "LowerLipRight", "Chin", "BrowInnerLeft", "BrowOuterLeft"};
const std::vector<double> kLengths = {0.1, 0.25, 0.5, 1.0, 2.0};

class GapFillCompare : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path session = dir_->path() / "session";
    sim::Simulate(SmallSession(session, 3, {core::Emotion::kNeutral, core::Emotion::kHappy}, Seed()));
    takes_ = new std::vector<FaceTake>();
    std::mt19937_64 rng = Rng(101);
    std::normal_distribution<double> noise(0.0, 0.2);
    std::vector<fs::path> dirs;
    for (const auto& entry : fs::directory_iterator(session / "takes")) dirs.push_back(entry.path());
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& take_dir : dirs) {
      FaceTake take;
      take.head = io::ReadC3d(take_dir / "markers.c3d");
      const Csv csv = ReadCsv(session / "truth" / take_dir.filename() / "markers_head.csv");
      take.truth.resize(take.head.frame_count(), 3 * take.head.marker_count());
      for (int m = 0; m < take.head.marker_count(); ++m) {
        const auto column = std::find(csv.header.begin(), csv.header.end(), take.head.marker_names[m] + "_x");
        ASSERT_NE(column, csv.header.end());
        take.truth.middleCols(3 * m, 3) = csv.values.middleCols(column - csv.header.begin(), 3);
        for (Index f = 0; f < take.head.frame_count(); ++f)
          if (take.head.IsPresent(f, m))
            for (int c = 0; c < 3; ++c)
              take.head.positions(f, 3 * m + c) = static_cast<float>(take.truth(f, 3 * m + c) + noise(rng));
      }
      takes_->push_back(std::move(take));
    }
  }
  static void TearDownTestSuite() {
    delete takes_;
    delete dir_;
  }

  enum class Damage { kNone, kDroppedFrames, kMissingDonors };

  // One cut per take, marker and length, at a seeded random place where the marker is present.
  static Measurement Measure(Damage damage, std::uint64_t salt) {
    Measurement m;
    std::mt19937_64 rng = Rng(salt);
    prep::GapFillOptions options;
    options.max_gap_s = 2.5;
    for (const FaceTake& source : *takes_) {
      core::Take base = source.head;
      if (damage == Damage::kDroppedFrames) {
        // About one dropped frame per 0.5 s: every marker missing for one sample.
        std::bernoulli_distribution drop(1.0 / (0.5 * base.rate_hz));
        for (Index f = 0; f < base.frame_count(); ++f)
          if (drop(rng))
            for (int j = 0; j < base.marker_count(); ++j) base.SetMissing(f, j);
      }
      for (const auto& name : kFacial) {
        const int marker = base.FindMarker(name);
        EXPECT_GE(marker, 0) << name;
        for (double seconds : kLengths) {
          const auto count = static_cast<Index>(std::lround(seconds * base.rate_hz));
          const auto starts = CleanStarts(source.head, marker, count, 4);
          if (starts.empty()) continue;
          const Index first = starts[std::uniform_int_distribution<std::size_t>(0, starts.size() - 1)(rng)];
          core::Take damaged = base;
          for (Index f = first; f < first + count; ++f) damaged.SetMissing(f, marker);
          if (damage == Damage::kMissingDonors) {
            // A third of the other markers lose a stretch of 0.3–1 gap lengths overlapping the cut.
            std::bernoulli_distribution pick(1.0 / 3.0);
            std::uniform_real_distribution<double> share(0.3, 1.0);
            for (int j = 0; j < damaged.marker_count(); ++j) {
              if (j == marker || !pick(rng)) continue;
              const auto span = std::max<Index>(1, static_cast<Index>(share(rng) * static_cast<double>(count)));
              const Index from = std::uniform_int_distribution<Index>(first - span, first + count)(rng);
              for (Index f = std::max<Index>(0, from); f < std::min(damaged.frame_count(), from + span); ++f)
                damaged.SetMissing(f, j);
            }
          }
          RunTrial(damaged, source.truth, marker, first, count, seconds, options, m);
        }
      }
    }
    return m;
  }

  // What the filler must do on facial data: beat PCHIP from 0.25 s on and both plain PCA
  // baselines at every length, and never choose worse than PCHIP on its own validation gaps.
  static void ExpectWins(const Measurement& m, bool all_lengths_vs_pca) {
    EXPECT_GT(m.trials, 100);
    EXPECT_GT(m.validated_gaps, 50);
    EXPECT_EQ(m.validation_violations, 0);
    for (double seconds : kLengths) {
      const auto rmse = [&](FillKind kind) { return m.table.at({seconds, kind}).Rmse(); };
      if (seconds >= 0.25) {
        EXPECT_LT(rmse(FillKind::kNew), rmse(FillKind::kPchip)) << seconds << " s";
      }
      if (all_lengths_vs_pca || seconds >= 0.25) {
        EXPECT_LT(rmse(FillKind::kNew), rmse(FillKind::kPca99)) << seconds << " s";
        EXPECT_LT(rmse(FillKind::kNew), rmse(FillKind::kPca999)) << seconds << " s";
      }
    }
  }

  static TempDir* dir_;
  static std::vector<FaceTake>* takes_;
};
TempDir* GapFillCompare::dir_ = nullptr;
std::vector<FaceTake>* GapFillCompare::takes_ = nullptr;

TEST_F(GapFillCompare, SimulatedFaceBeatsPchipAndPlainPca) {
  const Measurement m = Measure(Damage::kNone, 1);
  PrintTable("simulated face", m);
  ExpectWins(m, true);
}

TEST_F(GapFillCompare, DroppedFramesInsideGapsKeepTheModelFill) {
  const Measurement m = Measure(Damage::kDroppedFrames, 2);
  PrintTable("simulated face, one dropped frame per 0.5 s", m);
  ExpectWins(m, true);
}

TEST_F(GapFillCompare, MissingDonorsInsideTheWindow) {
  const Measurement m = Measure(Damage::kMissingDonors, 3);
  PrintTable("simulated face, a third of the other markers missing over part of each gap", m);
  ExpectWins(m, true);
}

}  // namespace
}  // namespace facecap::test
