#pragma once
// Synthesis's pruning bounds: per segment the run of plan times at which its dominance can matter
// (ValueRuns, as ReachedRuns in coarticulation_cost.h gives them), by the same criterion in far
// fewer evaluations.
//
// The criterion (coarticulation_cost.cpp, ReachRanges): floor_c, the largest over segment c and
// its three neighbours either way of their lowest log-dominance over territory c, bounds the
// largest log-dominance m(t) of any t in c from below; segment i is kept for c when its
// log-dominance at the point of c nearest to τᵢ is at least floor_c − plan.negligible_log_weight.
// ReachedRuns scans territory by territory outward until i is below the lowest floor of the whole
// rest of the utterance, which on an hour of labels is far past where i stops mattering (the
// scan was three times the cost of the evaluation it prunes). Here the floors are computed eight
// territories per vector from contiguous arrays, each segment is tested against eight territories
// per vector, and the scan stops with a closed-form reach per class: over a block of eight
// territories whose lowest threshold is T, a class with log A, rate and α is kept nowhere in the
// block unless τᵢ lies within ((log A − T) / rate)^(1/α) of the block; the least such bound of
// every block further out (a suffix minimum per class and side) says when no block further can
// keep i. Only the plan's times are evaluated, so each territory's floor and nearest point are
// taken at its first and last time rather than at its edges (session 30: 4 % fewer terms an hour
// than with the edges); a territory without times keeps its edges. Every term the criterion
// keeps at a time is kept; ties at float rounding may go either way (the tests compare against
// ReachedRuns' runs term by term and against the exact evaluator).
#include "training/coarticulation_cost.h"

namespace facecap::train {

// The runs of every segment of a covered plan (empty otherwise). On CPUs without AVX2 it is
// ReachedRuns.
ValueRuns SynthesisRuns(const UtterancePlan& plan, const double* const* blocks);
// The same runs into first[0, n) and length[0, n) for the plan's n segments (storage the caller
// owns, e.g. one buffer for every component); returns their total. Requires plan.covered.
std::int64_t SynthesisRunsInto(const UtterancePlan& plan, const double* const* blocks, std::int64_t* first,
                               std::int64_t* length);

}  // namespace facecap::train
