// Exact minimum-sum one-to-one assignment (the Assignment criterion's rule, and any policy that
// allocates agents to targets the same way).
//
// Given an n x m cost matrix (rows, e.g. agents; columns, e.g. their targets), find a matching that
// pairs every element of the smaller side with a distinct element of the other side so that the
// sum of the matched costs is minimal. Among optimal matchings the lexicographically smallest
// wins: compare row_to_col as a sequence over rows 0..n-1, an unmatched row counting as larger
// than every column. So with equal costs row 0 takes column 0, and with n > m the earlier rows
// are the matched ones.
//
// The optimum comes from the Hungarian method (O(k^3), k = max(n, m)); the tie-break fixes rows
// in order, each to the smallest choice that still admits an optimal completion, which costs
// O(n * m * k^3) in all: fine for swarm sizes (tens), not meant for thousands. Two totals within
// kTieTolerance * max(1, |optimum|) count as equal, so that rounding in a sum of distances does
// not decide a tie that is exact on paper.
#pragma once

#include <span>
#include <vector>

namespace prefmarl {

struct Matching {
  std::vector<int> row_to_col;  // size n; -1 for a row left unmatched (only when n > m)
  std::vector<int> col_to_row;  // size m; -1 for a column left unmatched (only when m > n)
  double total_cost = 0.0;      // sum of the matched costs
};

// Reusable solver: buffers grow to the largest problem seen and are kept, so solving the same
// size again (e.g. every step of a rollout) does not allocate.
class AssignmentSolver {
 public:
  static constexpr double kTieTolerance = 1e-9;

  // `cost` is row-major n x m (cost[i * m + j]), every entry finite; n, m >= 0.
  // Throws ConfigError naming the entry when a cost is not finite or the size does not match.
  // The reference stays valid until the next call.
  const Matching& Solve(int n, int m, std::span<const double> cost);

 private:
  // Optimal total over the rows and columns not yet fixed (matching min(rows, cols) of them),
  // or +infinity when too few rows remain to cover the columns.
  double RemainingOptimum(int n, int m, std::span<const double> cost);

  Matching result_;
  std::vector<char> row_fixed_, col_used_;
  std::vector<int> free_rows_, free_cols_;
  std::vector<double> choice_total_;  // best total per choice for the row being fixed
  // Hungarian workspace (1-based, square-or-wide orientation).
  std::vector<double> sub_, u_, v_, min_v_;
  std::vector<int> p_, way_;
  std::vector<char> used_;
};

// One-shot convenience over AssignmentSolver.
Matching MinSumMatching(int n, int m, std::span<const double> cost);

}  // namespace prefmarl
