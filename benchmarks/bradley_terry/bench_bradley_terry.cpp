// FitBradleyTerry at the reward-model check's size: 50,000 items (10,000 episodes x 5 pursuers)
// and 100,000 comparisons, on the problems of framework/include/prefmarl/testing/bt_problems.hpp. One fit per
// iteration; the counters give Ceres' iterations and the comparisons fitted per second.
#include <benchmark/benchmark.h>

#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/testing/bt_problems.hpp"

namespace {

using prefmarl::BtFitOptions;
using prefmarl::testing::GroupedBtProblem;

void Fit(benchmark::State& state, const GroupedBtProblem& problem, const BtFitOptions& options) {
  int iterations = 0;
  for (auto _ : state) {
    const prefmarl::BtFitSummary fit =
        prefmarl::FitBradleyTerry(static_cast<int32_t>(problem.truth.size()), problem.comparisons, options);
    if (!fit.converged) state.SkipWithError("the fit did not converge");
    iterations = fit.iterations;
  }
  state.counters["ceres_iterations"] = iterations;
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(problem.comparisons.size()));
}

BtFitOptions Options(double l2_penalty, bool standard_errors) {
  BtFitOptions options;
  options.l2_penalty = l2_penalty;
  options.compute_standard_errors = standard_errors;
  return options;
}

// Pursuers compared within their episode, winners drawn from the model (the ridge keeps the
// 10,000 unlinked episodes on one scale); arguments: standard errors (0/1).
void BM_WithinEpisodes(benchmark::State& state) {
  static const GroupedBtProblem problem = prefmarl::testing::WithinGroupComparisons(10000, 5, 10, false, 1);
  Fit(state, problem, Options(1.0, state.range(0) != 0));
}

// The same with noise-free labels (the better pursuer always wins): separable, so the scores are
// held only by a small ridge term, the slowest case for Levenberg-Marquardt here.
void BM_WithinEpisodesSeparable(benchmark::State& state) {
  static const GroupedBtProblem problem = prefmarl::testing::WithinGroupComparisons(10000, 5, 10, true, 1);
  Fit(state, problem, Options(0.01, false));
}

// One large group of items compared at random: kAuto picks conjugate gradients.
void BM_RandomPairs(benchmark::State& state) {
  static const GroupedBtProblem problem = prefmarl::testing::RandomComparisons(50000, 100000, 1);
  Fit(state, problem, Options(0.1, false));
}

BENCHMARK(BM_WithinEpisodes)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_WithinEpisodesSeparable)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_RandomPairs)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
