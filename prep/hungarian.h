#pragma once
// Rectangular linear assignment with a "no assignment" option, for labelling markers: each row
// (a marker) takes at most one column (a point) and each column goes to at most one row.
//
// Contract: `cost` is rows × cols (either may be larger or zero). A pair is allowed when its cost
// is finite and strictly below `unassigned_cost`; other pairs (NaN, ±inf, too expensive) are
// forbidden — this is how a gate keeps far pairs apart. The solver minimises
//   Σ cost(assigned pairs) + unassigned_cost × (rows left unassigned)
// exactly (shortest augmenting paths, Jonker–Volgenant style, O(n²·m) per connected block).
// Unassigned columns cost nothing: points not taken by any marker are simply left over (ghosts).
// `unassigned_cost` must be > 0 and finite.
#include <vector>

#include <Eigen/Core>

namespace facecap::prep {

struct Assignment {
  std::vector<int> row_to_col;  // per row the column, or −1
  std::vector<int> col_to_row;  // per column the row, or −1
  double total_cost = 0.0;      // the minimised objective above
};

// Splits the allowed pairs into connected blocks first, so a sparse (well-gated) problem costs
// little more than its number of allowed pairs.
Assignment SolveAssignment(const Eigen::MatrixXd& cost, double unassigned_cost);

}  // namespace facecap::prep
