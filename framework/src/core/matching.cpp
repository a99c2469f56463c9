#include "prefmarl/core/matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

}  // namespace

double AssignmentSolver::RemainingOptimum(int n, int m, std::span<const double> cost) {
  free_rows_.clear();
  free_cols_.clear();
  for (int i = 0; i < n; ++i) {
    if (!row_fixed_[i]) free_rows_.push_back(i);
  }
  for (int j = 0; j < m; ++j) {
    if (!col_used_[j]) free_cols_.push_back(j);
  }
  const int r = static_cast<int>(free_rows_.size());
  const int c = static_cast<int>(free_cols_.size());
  // With n > m every column must end up matched; with n <= m every row must.
  if (n > m && r < c) return kInfinity;
  if (r == 0 || c == 0) return 0.0;

  // The Hungarian method below wants no more rows than columns: transpose when needed.
  const bool transposed = r > c;
  const int a = transposed ? c : r;
  const int b = transposed ? r : c;
  sub_.resize(static_cast<std::size_t>(a + 1) * (b + 1));
  auto at = [&](int i, int j) -> double& { return sub_[static_cast<std::size_t>(i) * (b + 1) + j]; };
  for (int i = 1; i <= a; ++i) {
    for (int j = 1; j <= b; ++j) {
      const int row = transposed ? free_rows_[j - 1] : free_rows_[i - 1];
      const int col = transposed ? free_cols_[i - 1] : free_cols_[j - 1];
      at(i, j) = cost[static_cast<std::size_t>(row) * m + col];
    }
  }

  u_.assign(a + 1, 0.0);
  v_.assign(b + 1, 0.0);
  p_.assign(b + 1, 0);
  way_.assign(b + 1, 0);
  for (int i = 1; i <= a; ++i) {
    p_[0] = i;
    int j0 = 0;
    min_v_.assign(b + 1, kInfinity);
    used_.assign(b + 1, 0);
    do {
      used_[j0] = 1;
      const int i0 = p_[j0];
      double delta = kInfinity;
      int j1 = 0;
      for (int j = 1; j <= b; ++j) {
        if (used_[j]) continue;
        const double reduced = at(i0, j) - u_[i0] - v_[j];
        if (reduced < min_v_[j]) {
          min_v_[j] = reduced;
          way_[j] = j0;
        }
        if (min_v_[j] < delta) {
          delta = min_v_[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= b; ++j) {
        if (used_[j]) {
          u_[p_[j]] += delta;
          v_[j] -= delta;
        } else {
          min_v_[j] -= delta;
        }
      }
      j0 = j1;
    } while (p_[j0] != 0);
    do {
      const int j1 = way_[j0];
      p_[j0] = p_[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  // Summing the matched entries (rather than reading the dual) keeps the total as exact as the
  // costs themselves.
  double total = 0.0;
  for (int j = 1; j <= b; ++j) {
    if (p_[j] != 0) total += at(p_[j], j);
  }
  return total;
}

const Matching& AssignmentSolver::Solve(int n, int m, std::span<const double> cost) {
  if (n < 0 || m < 0) {
    throw ConfigError("assignment: matrix size " + std::to_string(n) + " x " + std::to_string(m) +
                      " is negative");
  }
  const std::size_t expected = static_cast<std::size_t>(n) * m;
  if (cost.size() != expected) {
    throw ConfigError("assignment: cost has " + std::to_string(cost.size()) + " entries, a " +
                      std::to_string(n) + " x " + std::to_string(m) + " matrix needs " +
                      std::to_string(expected));
  }
  for (std::size_t k = 0; k < expected; ++k) {
    if (!std::isfinite(cost[k])) {
      throw ConfigError("assignment: cost[" + std::to_string(k / m) + "][" + std::to_string(k % m) +
                        "] is " + std::to_string(cost[k]) + "; every cost must be finite");
    }
  }

  result_.row_to_col.assign(n, -1);
  result_.col_to_row.assign(m, -1);
  result_.total_cost = 0.0;
  row_fixed_.assign(n, 0);
  col_used_.assign(m, 0);

  // Fix rows in order, each to the smallest choice (columns ascending, then "unmatched") whose
  // best completion is optimal; the best completion over all choices is the optimum itself.
  double fixed_cost = 0.0;
  for (int i = 0; i < n; ++i) {
    row_fixed_[i] = 1;
    const int num_choices = m + (n > m ? 1 : 0);
    choice_total_.assign(num_choices, kInfinity);
    double best_total = kInfinity;
    for (int choice = 0; choice < num_choices; ++choice) {
      const bool unmatched = choice == m;
      if (!unmatched && col_used_[choice]) continue;
      double total = fixed_cost;
      if (!unmatched) {
        col_used_[choice] = 1;
        total += cost[static_cast<std::size_t>(i) * m + choice];
      }
      total += RemainingOptimum(n, m, cost);
      if (!unmatched) col_used_[choice] = 0;
      choice_total_[choice] = total;
      best_total = std::min(best_total, total);
    }
    const double tolerance = kTieTolerance * std::max(1.0, std::abs(best_total));
    int chosen = 0;
    while (choice_total_[chosen] > best_total + tolerance) ++chosen;
    if (chosen < m) {
      col_used_[chosen] = 1;
      result_.row_to_col[i] = chosen;
      result_.col_to_row[chosen] = i;
      fixed_cost += cost[static_cast<std::size_t>(i) * m + chosen];
    }
  }
  result_.total_cost = fixed_cost;
  return result_;
}

Matching MinSumMatching(int n, int m, std::span<const double> cost) {
  AssignmentSolver solver;
  return solver.Solve(n, m, cost);
}

}  // namespace prefmarl
