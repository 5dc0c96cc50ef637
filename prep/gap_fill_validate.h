#pragma once
// The per-gap choice of the gap filler (prep/gap_fill.h, "The choice"). Internal to prep.
#include <limits>
#include <string>
#include <vector>

#include "prep/gap_fill.h"
#include "prep/gap_fill_internal.h"

namespace facecap::prep::gap_internal {

struct Choice {
  bool filled = false;
  Fill values;            // every frame of the gap (kInvalid ones too; only fillable ones are written)
  std::string method;     // "pchip", "pca", "rigid", "pattern"; empty when not filled
  std::string detail, reason;
  bool fallback = false;  // the method asked for was not possible: PCHIP instead
  int components = 0;     // PCA components used
  int validation_gaps = 0;
  Index validation_frames = 0;  // their length (the gap's, or shorter where the take has no room)
  double validation_rmse = std::numeric_limits<double>::quiet_NaN();
  double pchip_rmse = std::numeric_limits<double>::quiet_NaN();
};

// Up to `wanted` artificial gaps of `length` frames of `gap`'s marker inside `window`, where the
// marker is usable over the gap and kResidualAnchors frames either side, spread evenly.
std::vector<Gap> ValidationGaps(const Data& d, const Gap& gap, Index length, const Window& window, int wanted);

// Fills one interior gap of at most max_gap_s by the method the options and the validation choose.
Choice ChooseAndFill(const Data& d, const Gap& gap, double rate_hz, const GapFillOptions& options,
                     const std::vector<std::string>& names);

}  // namespace facecap::prep::gap_internal
