#pragma once
// What a real forced aligner gets wrong besides the small boundary jitter every alignment has
// (issue 18): now and then a boundary lands 30–80 ms off (a weak transition, a voiced stop), a
// short phone is not found at all and its neighbour takes its time, a long one is cut in two.
// Published evaluations of forced aligners on read speech put 85–95 % of boundaries within 20 ms
// of a human's; the defaults give the simulated aligner about that (with the ±8 ms jitter).
#include <random>
#include <vector>

#include "core/annotation.h"

namespace facecap::sim {

struct AlignerErrorOptions {
  double misplaced_boundary_rate = 0.08;  // inner boundaries moved by misplaced_min_s … misplaced_max_s
  double misplaced_min_s = 0.030, misplaced_max_s = 0.080;
  double merge_rate = 0.15;   // phones shorter than short_phone_s that vanish into a neighbour
  double short_phone_s = 0.050;
  double split_rate = 0.05;   // phones longer than long_phone_s cut in two (both halves keep the label)
  double long_phone_s = 0.150;
  // All rates 0: the aligner has only its jitter (the simple actor's sessions).
  static AlignerErrorOptions None() { return {0.0, 0.030, 0.080, 0.0, 0.050, 0.0, 0.150}; }
  bool any() const { return misplaced_boundary_rate > 0 || merge_rate > 0 || split_rate > 0; }
  // Throws OptionsError naming the field: rates in [0, 1], 0.001 <= misplaced_min_s <=
  // misplaced_max_s <= 0.2, short_phone_s in [0.001, 0.2], long_phone_s in [0.05, 1].
  void Check() const;
};

// What the errors did to one utterance (for tests and docs).
struct AlignerErrorCounts {
  int boundaries = 0, misplaced = 0;  // inner boundaries before the errors, and how many were moved
  int short_phones = 0, merged = 0;
  int long_phones = 0, split = 0;
};

// Applies the errors to one utterance's phone intervals (contiguous, in time order, the first and
// last being its leading and trailing silence, which are never merged or split). A moved boundary
// stays between its neighbours' other boundaries with 10 ms to spare (an aligner keeps the order);
// a merged phone goes to its longer neighbour. No draws at all when !options.any(), so sessions
// without errors are what they were.
AlignerErrorCounts ApplyAlignerErrors(std::vector<core::Interval>& phones, const AlignerErrorOptions& options,
                                      std::mt19937_64& rng);

}  // namespace facecap::sim
