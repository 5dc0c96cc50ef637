#pragma once
// Shared by the gap-filling measurements (gap_fill_compare_test, gap_fill_real_test): gaps cut
// where the truth is known, filled by the new filler, by PCHIP and by a plain PCA baseline that
// the tests implement themselves, and the errors tabulated per gap length.
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/take.h"
#include "prep/gap_fill.h"

namespace facecap::test {

// The baseline: Gløersen & Federolf (2016) in its plain form — a PCA of the frames where every
// marker is present (mean-centred, mm), the gap's marker reconstructed at each gap frame by least
// squares from the markers present there with the components explaining `variance`, and
// MocapRecovery's linear edge correction (the reconstruction's error at the last frame before and
// the first after the gap, blended across it). Frames where nothing is present are interpolated
// linearly. Fewer than 20 complete frames: PCHIP, as the method cannot run.
Eigen::MatrixX3d PlainPcaFill(const core::Take& take, int marker, Eigen::Index first, Eigen::Index count,
                              double variance);

enum class FillKind { kNew, kPchip, kPca99, kPca999 };
const char* Name(FillKind kind);

struct ErrorStats {
  double sum2 = 0;               // squared 3-D errors over every sample
  std::int64_t samples = 0;
  std::vector<double> trials;    // per-trial 3-D RMSE
  double Rmse() const;           // pooled over samples
  double Median() const;
  double P90() const;
};

struct Measurement {
  std::map<std::pair<double, FillKind>, ErrorStats> table;  // (gap length s, method)
  int trials = 0;
  int validated_gaps = 0;        // new filler gaps with validation gaps
  int validation_violations = 0; // chosen validation error above PCHIP's (must stay 0 in kAuto)
  std::map<std::string, int> methods_chosen;
};

// One trial: `damaged` already lacks [first, first + count) of `marker` (and whatever else the
// scenario removed); `truth` (frames × 3·markers, NaN unknown) holds the values to compare with.
void RunTrial(const core::Take& damaged, const Eigen::MatrixXd& truth, int marker, Eigen::Index first,
              Eigen::Index count, double length_s, const prep::GapFillOptions& options, Measurement& out);

// Starts where `marker` is present over [s − margin, s + count + margin) in `take`, or none.
std::vector<Eigen::Index> CleanStarts(const core::Take& take, int marker, Eigen::Index count, Eigen::Index margin);

// The table as printed and copied into docs/gap-filling.md.
void PrintTable(const std::string& title, const Measurement& m);

}  // namespace facecap::test
