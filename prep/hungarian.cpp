#include "prep/hungarian.h"

#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace facecap::prep {
namespace {

bool Allowed(double c, double unassigned_cost) { return std::isfinite(c) && c < unassigned_cost; }

int FindRoot(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Dense block: rows × cols with forbidden entries as +inf. Every row gets a private dummy column
// costing `unassigned`, so a feasible full assignment always exists and the classic square/
// rectangular shortest-augmenting-path algorithm (rows ≤ columns) applies unchanged.
void SolveDense(const std::vector<int>& rows, const std::vector<int>& cols, const Eigen::MatrixXd& cost,
                double unassigned, Assignment& out) {
  const int n = static_cast<int>(rows.size());
  const int m = static_cast<int>(cols.size()) + n;
  const double inf = std::numeric_limits<double>::infinity();
  auto c = [&](int i, int j) -> double {  // 1-based
    if (j <= static_cast<int>(cols.size())) {
      const double v = cost(rows[i - 1], cols[j - 1]);
      return Allowed(v, unassigned) ? v : inf;
    }
    return j - static_cast<int>(cols.size()) == i ? unassigned : inf;
  };
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), min_to(m + 1);
  std::vector<int> match(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    match[0] = i;
    int j0 = 0;
    std::fill(min_to.begin(), min_to.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = match[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cij = c(i0, j);
        if (cij < inf) {
          const double reduced = cij - u[i0] - v[j];
          if (reduced < min_to[j]) min_to[j] = reduced, way[j] = j0;
        }
        if (min_to[j] < delta) delta = min_to[j], j1 = j;
      }
      FACECAP_CHECK(j1 != 0);  // the row's dummy column keeps every row feasible
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[match[j]] += delta;
          v[j] -= delta;
        } else {
          min_to[j] -= delta;
        }
      }
      j0 = j1;
    } while (match[j0] != 0);
    do {
      const int j1 = way[j0];
      match[j0] = match[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= static_cast<int>(cols.size()); ++j) {
    if (match[j] == 0) continue;
    const int r = rows[match[j] - 1], col = cols[j - 1];
    out.row_to_col[r] = col;
    out.col_to_row[col] = r;
  }
}

}  // namespace

Assignment SolveAssignment(const Eigen::MatrixXd& cost, double unassigned_cost) {
  FACECAP_CHECK(std::isfinite(unassigned_cost) && unassigned_cost > 0);
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  Assignment out;
  out.row_to_col.assign(rows, -1);
  out.col_to_row.assign(cols, -1);
  // Connected blocks of the allowed-pair graph: nodes 0..rows-1 are rows, rows.. are columns.
  std::vector<int> parent(rows + cols);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> degree(rows, 0);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if (Allowed(cost(i, j), unassigned_cost)) {
        ++degree[i];
        parent[FindRoot(parent, i)] = FindRoot(parent, rows + j);
      }
  std::vector<std::vector<int>> block_rows(rows + cols), block_cols(rows + cols);
  for (int i = 0; i < rows; ++i)
    if (degree[i] > 0) block_rows[FindRoot(parent, i)].push_back(i);
  for (int j = 0; j < cols; ++j) block_cols[FindRoot(parent, rows + j)].push_back(j);
  for (int b = 0; b < rows + cols; ++b) {
    if (block_rows[b].empty()) continue;
    if (block_rows[b].size() == 1 && block_cols[b].size() == 1) {  // the common, unambiguous case
      out.row_to_col[block_rows[b][0]] = block_cols[b][0];
      out.col_to_row[block_cols[b][0]] = block_rows[b][0];
      continue;
    }
    SolveDense(block_rows[b], block_cols[b], cost, unassigned_cost, out);
  }
  for (int i = 0; i < rows; ++i)
    out.total_cost += out.row_to_col[i] >= 0 ? cost(i, out.row_to_col[i]) : unassigned_cost;
  return out;
}

}  // namespace facecap::prep
