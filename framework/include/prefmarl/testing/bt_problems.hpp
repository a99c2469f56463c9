// Synthetic Bradley-Terry data with known scores, shared by the Bradley-Terry tests and their
// benchmark so that both fit the same problems. Header-only: the benchmark program includes it
// without linking the test support library.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl::testing {

inline double BtWinProbability(double margin) { return 1.0 / (1.0 + std::exp(-margin)); }

// `per_pair` comparisons of every pair of items, drawn from the model with scores `truth`, as
// two counted comparisons per pair (either count may be 0).
inline std::vector<BtComparison> SampleAllPairs(const std::vector<double>& truth, int per_pair, Rng& rng) {
  std::vector<BtComparison> comparisons;
  for (int32_t i = 0; i < static_cast<int32_t>(truth.size()); ++i) {
    for (int32_t j = i + 1; j < static_cast<int32_t>(truth.size()); ++j) {
      int wins = 0;
      for (int k = 0; k < per_pair; ++k) wins += rng.Uniform() < BtWinProbability(truth[i] - truth[j]);
      comparisons.push_back({i, j, static_cast<double>(wins)});
      comparisons.push_back({j, i, static_cast<double>(per_pair - wins)});
    }
  }
  return comparisons;
}

// The shape of the reward-model check: item e * group_size + k is member k of group e (learning
// agent k of episode e), true scores standard normal from `seed`, and `per_group` comparisons of two
// distinct members of each group. The winner is drawn from the model, or, when `separable`, is
// always the member with the higher true score (a noise-free evaluator's labels).
struct GroupedBtProblem {
  std::vector<double> truth;
  std::vector<BtComparison> comparisons;
};

inline GroupedBtProblem WithinGroupComparisons(int32_t groups, int32_t group_size, int per_group, bool separable,
                                               uint64_t seed) {
  Rng rng(seed);
  GroupedBtProblem problem;
  problem.truth.resize(static_cast<std::size_t>(groups) * group_size);
  for (double& t : problem.truth) t = rng.Normal();
  for (int32_t e = 0; e < groups; ++e) {
    for (int k = 0; k < per_group; ++k) {
      const int32_t i = e * group_size + static_cast<int32_t>(rng.Below(group_size));
      int32_t j = e * group_size + static_cast<int32_t>(rng.Below(group_size - 1));
      j += j >= i;
      const double margin = problem.truth[i] - problem.truth[j];
      const bool i_wins = separable ? margin > 0.0 : rng.Uniform() < BtWinProbability(margin);
      problem.comparisons.push_back({i_wins ? i : j, i_wins ? j : i, 1.0});
    }
  }
  return problem;
}

// `count` comparisons of two distinct items drawn uniformly among `num_items` (true scores
// standard normal from `seed`), winners drawn from the model: one large group with no structure,
// the hard case for a sparse factorisation.
inline GroupedBtProblem RandomComparisons(int32_t num_items, int count, uint64_t seed) {
  Rng rng(seed);
  GroupedBtProblem problem;
  problem.truth.resize(num_items);
  for (double& t : problem.truth) t = rng.Normal();
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<int32_t>(rng.Below(num_items));
    auto j = static_cast<int32_t>(rng.Below(num_items - 1));
    j += j >= i;
    const bool i_wins = rng.Uniform() < BtWinProbability(problem.truth[i] - problem.truth[j]);
    problem.comparisons.push_back({i_wins ? i : j, i_wins ? j : i, 1.0});
  }
  return problem;
}

}  // namespace prefmarl::testing
