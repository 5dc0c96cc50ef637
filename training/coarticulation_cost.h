#pragma once
// The least-squares cost of one utterance under the Cohen-Massaro model (docs/model.md §3), with
// analytic derivatives, for Ceres.
//
// Parameters, one block of kClassBlockSize per viseme class that occurs in the utterance:
//   [0] T        target (score units)
//   [1] log A    dominance magnitude, A = e^p1 > 0
//   [2] log θ    anticipatory rate,  θ = e^p2 > 0 (s^−α)
//   [3] log φ    carry-over rate,    φ = e^p3 > 0 (s^−α)
//   [4] α        decay shape, bounded to [kMinDominanceAlpha, kMaxDominanceAlpha] by the solver
// The log parametrisation keeps magnitudes and rates positive without bounds; α keeps its meaning
// and gets box bounds. Residual k is z(t_k) − y_k for each valid frame of the utterance.
//
// Derivatives (w_i = e^{l_i − m}, S = Σ w_i, z = Σ w_i T_{v_i} / S, l_i = log A − rate·d_i^α):
//   ∂z/∂T_v      = Σ_{i: v_i = v} w_i / S
//   ∂z/∂l_i      = w_i (T_{v_i} − z) / S
//   ∂l_i/∂log A  = 1,  ∂l_i/∂log rate = −rate·d^α,  ∂l_i/∂α = −rate·d^α·log d   (0 at d = 0)
// and only the rate of the side t is on (θ before the centre, φ after it) gets a derivative.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "core/articulation/cohen_massaro.h"

namespace facecap::train {

inline constexpr int kClassBlockSize = 5;

// Segments whose log-dominance at t lies more than this below the largest one are skipped: their
// relative weight is below e^−25 ≈ 1.4e−11, so z moves by less than 1e−9 of the target spread.
// This is what makes the cost linear in the number of segments a frame can actually see.
inline constexpr double kNegligibleLogWeight = 25.0;
// Synthesis writes FAPs that files round to whole FAPU; e^−12 ≈ 6e−6 of the largest weight
// moves z by well under 1e−3 of the target spread (< 0.1 FAPU) and halves the segments evaluated.
inline constexpr double kSynthesisLogWeight = 12.0;

// The timing of one utterance, shared by every PCA component: the segments (viseme classes as
// model class indices) and the frames used. Memory is linear in frames + segments.
struct UtterancePlan {
  std::vector<core::Segment> segments;
  std::vector<std::int64_t> rows;  // frame index of each used time
  std::vector<double> times_s;     // rows / fps
  double negligible_log_weight = kNegligibleLogWeight;  // pruning cut-off, see above
  // Values (not derivatives) in float arithmetic: synthesis, whose FAPs files round to whole FAPU.
  bool single_precision = false;
  std::vector<int> classes;        // distinct classes of the segments, ascending: the block order
  std::vector<int> segment_block;  // per segment: index into `classes`
  // Pruning (see EvaluatePlan), when the segments are in time order (`ordered`): segment c's
  // territory [territory_start[c], territory_end[c]) runs from its start to the next one's (the
  // first and last are unbounded outward); per time the segment whose territory holds it; per
  // segment its run of times [segment_first_time[c], segment_end_time[c]).
  bool ordered = false;
  bool covered = false;  // ordered and non-empty: every time has a territory
  std::vector<double> territory_start, territory_end;
  std::vector<int> time_segment;
  std::vector<std::int64_t> segment_first_time, segment_end_time;
  // Builds the plan; requires CheckSegments to pass.
  static UtterancePlan Make(std::vector<core::Segment> segments, std::vector<std::int64_t> rows, double fps);
};

// z(t_k) for every time of the plan and (optionally) the derivatives: `jacobians[b]` (times ×
// kClassBlockSize, row-major) for block b of plan.classes, zeroed here first; null entries are
// skipped. `blocks[b]` points at class plan.classes[b]'s parameters.
void EvaluatePlan(const UtterancePlan& plan, const double* const* blocks, double* values, double* const* jacobians);

// The Jacobian's factors that do not depend on the targets, for variable projection (the targets
// enter z linearly and are solved for, training/coarticulation_varpro.h): the same rows as
// EvaluatePlan's Jacobian, but each dominance column without its factor (T_v − z(t_k)), the same
// for every term of class v at t_k. So row k of `factors[b]` is [∂z/∂T_v, Σ g_i, −Σ g_i·rate·d^α
// (θ side), the same on the φ side, −Σ g_i·rate·d^α·log d] over the terms i of the class, g_i = w_i / S,
// and the Jacobian at any targets is column 0 and (T_v − z(t_k)) times columns 1–4.
void EvaluateJacobianFactors(const UtterancePlan& plan, const double* const* blocks, double* values,
                             double* const* factors);

// EvaluatePlan's values and Jacobian, the Jacobian as one row-major matrix of plan.rows.size() rows:
// block b's row k at jacobian[k·stride + 5b .. + 5). stride ≥ 5 × plan.classes.size(); the whole
// matrix (stride columns, padding included) is zeroed first.
void EvaluatePlanJacobianMatrix(const UtterancePlan& plan, const double* const* blocks, double* values, double* jacobian,
                                std::int64_t stride);

// Values-only evaluation in two steps, so that a caller evaluating many components can schedule
// the biggest first (synthesis): per segment the contiguous run of plan times at which its
// dominance can matter (the pruning above), then the values. For a covered plan, EvaluatePlan
// without Jacobians is ReachedRuns then EvaluateRuns.
struct ValueRuns {
  std::vector<std::int64_t> first, length;  // per segment: its run of plan times
  std::int64_t total = 0;                   // Σ length, the work of EvaluateRuns
};
ValueRuns ReachedRuns(const UtterancePlan& plan, const double* const* blocks);  // empty unless plan.covered
// The single-precision kernels: AVX2 + FMA where the CPU has them (kAuto), or the portable Eigen
// build (kPortable, also what kAuto picks elsewhere). Double precision always runs portably.
enum class ValuesKernel { kAuto, kPortable };
void EvaluateRuns(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs, double* values,
                  ValuesKernel kernel = ValuesKernel::kAuto);

// EvaluateRuns works in tiles of this many consecutive plan times: a tile's log-dominances are
// written and read back while they are in cache (an hour's runs as one buffer were hundreds of MB
// written, page-faulted and read again), and tiles are independent, so one component's tiles can
// go to several threads.
inline constexpr std::int64_t kValueTileTimes = 128;

// Per tile the segments whose runs reach it (ascending, so every time sums its terms in segment
// order whatever the tiling), with each segment's parameters looked up once.
struct ValueTiles {
  struct Term {
    double tau, log_a, theta, phi, alpha, target;
  };
  std::vector<Term> terms;                 // per segment
  std::vector<std::int64_t> tile_start;    // per tile + 1: its entries in `segments`
  std::vector<int> segments;
  std::vector<std::int64_t> tile_work;     // per tile: Σ of its segments' times inside it
  std::size_t tile_count() const { return tile_start.empty() ? 0 : tile_start.size() - 1; }
};
ValueTiles TilesOf(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs);
// Writes values[k] for the times of tiles [first_tile, end_tile) only; every time must lie in some run.
void EvaluateTiles(const UtterancePlan& plan, const ValueRuns& runs, const ValueTiles& tiles, std::size_t first_tile,
                   std::size_t end_tile, double* values, ValuesKernel kernel = ValuesKernel::kAuto);

// Ceres cost: residual k = z(t_k) − values[k]. `values` must hold one entry per plan time and
// outlive the cost (it is not copied: one copy per component is enough).
class CohenMassaroUtteranceCost final : public ceres::CostFunction {
 public:
  CohenMassaroUtteranceCost(const UtterancePlan* plan, const double* values);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const UtterancePlan* plan_;
  const double* values_;
};

// Converts between a class block and core::DominanceParameters + target.
void ToBlock(double target, const core::DominanceParameters& dominance, double* block);
core::DominanceParameters DominanceOf(const double* block);

}  // namespace facecap::train
