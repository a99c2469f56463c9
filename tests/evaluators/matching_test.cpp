#include "prefmarl/core/matching.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl {
namespace {

// Reference by enumeration: every assignment vector in lexicographic order (m = unmatched, the
// largest value), keeping the first one of strictly smallest cost.
std::vector<int> BruteForce(int n, int m, const std::vector<double>& cost, double* best_cost) {
  const int matched = std::min(n, m);
  std::vector<int> current(n, 0), best;
  *best_cost = std::numeric_limits<double>::infinity();
  std::vector<char> used(m, 0);
  auto recurse = [&](auto&& self, int row, int count, double sum) -> void {
    if (row == n) {
      if (count == matched && sum < *best_cost) {
        *best_cost = sum;
        best = current;
      }
      return;
    }
    for (int c = 0; c <= m; ++c) {
      if (c < m && used[c]) continue;
      if (c == m && n - row - 1 < matched - count) continue;  // would leave the smaller side short
      current[row] = c;
      if (c < m) used[c] = 1;
      self(self, row + 1, count + (c < m), sum + (c < m ? cost[row * m + c] : 0.0));
      if (c < m) used[c] = 0;
    }
  };
  recurse(recurse, 0, 0, 0.0);
  for (int& c : best) {
    if (c == m) c = -1;
  }
  return best;
}

TEST(MatchingTest, PicksTheMinimumSum) {
  // Greedy (row 0 takes its cheapest column 0) would cost 1 + 10; the optimum is 2 + 3.
  const std::vector<double> cost = {1, 2, 3, 10};
  const Matching m = MinSumMatching(2, 2, cost);
  EXPECT_EQ(m.row_to_col, (std::vector<int>{1, 0}));
  EXPECT_EQ(m.col_to_row, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(m.total_cost, 5.0);
}

TEST(MatchingTest, TiesGoToTheLexicographicallySmallestMatching) {
  const std::vector<double> equal(9, 4.0);
  EXPECT_EQ(MinSumMatching(3, 3, equal).row_to_col, (std::vector<int>{0, 1, 2}));
  // Two optimal matchings of cost 2: {0->1, 1->0} and {0->0, 1->1}; the second is smaller.
  const std::vector<double> cost = {1, 0, 2, 1};
  EXPECT_EQ(MinSumMatching(2, 2, cost).row_to_col, (std::vector<int>{0, 1}));
}

TEST(MatchingTest, MoreRowsThanColumnsMatchesEveryColumnAndEarlierRowsOnTies) {
  const std::vector<double> cost = {5, 5, 5};  // 3 x 1, all equal
  const Matching m = MinSumMatching(3, 1, cost);
  EXPECT_EQ(m.row_to_col, (std::vector<int>{0, -1, -1}));
  EXPECT_EQ(m.col_to_row, (std::vector<int>{0}));
  const std::vector<double> cost2 = {9, 9, 1, 9, 9, 1};  // 3 x 2: rows 1 and 2 are the cheap ones
  const Matching m2 = MinSumMatching(3, 2, cost2);
  EXPECT_EQ(m2.row_to_col, (std::vector<int>{-1, 0, 1}));
  EXPECT_EQ(m2.col_to_row, (std::vector<int>{1, 2}));
  EXPECT_DOUBLE_EQ(m2.total_cost, 2.0);
}

TEST(MatchingTest, MoreColumnsThanRowsMatchesEveryRow) {
  const std::vector<double> cost = {3, 1, 2, 1, 5, 0};  // 2 x 3
  const Matching m = MinSumMatching(2, 3, cost);
  EXPECT_EQ(m.row_to_col, (std::vector<int>{1, 2}));
  EXPECT_EQ(m.col_to_row, (std::vector<int>{-1, 0, 1}));
  EXPECT_DOUBLE_EQ(m.total_cost, 1.0);
}

TEST(MatchingTest, EmptySidesGiveAnEmptyMatching) {
  EXPECT_TRUE(MinSumMatching(0, 0, {}).row_to_col.empty());
  const Matching rows_only = MinSumMatching(2, 0, {});
  EXPECT_EQ(rows_only.row_to_col, (std::vector<int>{-1, -1}));
  EXPECT_DOUBLE_EQ(rows_only.total_cost, 0.0);
  const Matching cols_only = MinSumMatching(0, 3, {});
  EXPECT_EQ(cols_only.col_to_row, (std::vector<int>{-1, -1, -1}));
}

TEST(MatchingTest, AgreesWithEnumerationOnRandomMatricesWithManyTies) {
  AssignmentSolver solver;  // reused across sizes on purpose
  Rng rng(12345);
  for (int trial = 0; trial < 600; ++trial) {
    const int n = 1 + static_cast<int>(rng.Below(5));
    const int m = 1 + static_cast<int>(rng.Below(5));
    // Small integers make exact ties common; every third trial uses real-valued costs.
    const bool integer = trial % 3 != 0;
    std::vector<double> cost(static_cast<std::size_t>(n) * m);
    for (double& c : cost) c = integer ? static_cast<double>(rng.Below(4)) : rng.Uniform(0.0, 1000.0);
    double expected_cost = 0.0;
    const std::vector<int> expected = BruteForce(n, m, cost, &expected_cost);
    const Matching& got = solver.Solve(n, m, cost);
    ASSERT_EQ(got.row_to_col, expected) << "trial " << trial << " n=" << n << " m=" << m;
    ASSERT_NEAR(got.total_cost, expected_cost, 1e-9 * std::max(1.0, expected_cost));
    for (int i = 0; i < n; ++i) {
      if (got.row_to_col[i] >= 0) {
        ASSERT_EQ(got.col_to_row[got.row_to_col[i]], i);
      }
    }
  }
}

TEST(MatchingTest, RejectsNonFiniteCostsAndWrongSizes) {
  const std::vector<double> cost = {1.0, std::nan(""), 2.0, 3.0};
  try {
    MinSumMatching(2, 2, cost);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cost[0][1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MinSumMatching(2, 3, cost), ConfigError);
}

}  // namespace
}  // namespace prefmarl
