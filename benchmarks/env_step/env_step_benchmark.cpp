// Stepping a batch of usv_pursuit games with uniformly random actions, observations included.
// An env-step is one step of one game; items_per_second reports env-steps/s. Arguments: games in
// the batch, threads. benchmarks/env_step/env_step.py steps the same batch of 256 from Python beside it.
#include <benchmark/benchmark.h>

#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/random.hpp"

namespace {

void BM_UsvPursuitStep(benchmark::State& state) {
  const int num_envs = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  auto env = prefmarl::CreateEnvironment(prefmarl::LoadedRegistry(), "usv_pursuit", YAML::Node(), {num_envs, threads});
  env->Reset(1);
  const auto& spec = env->Spec();
  // Pre-drawn actions, so the benchmark times the environment and not a random generator.
  constexpr int kActionSets = 64;
  prefmarl::Rng rng(7);
  std::vector<std::vector<int32_t>> actions(kActionSets,
                                            std::vector<int32_t>(static_cast<std::size_t>(num_envs) * spec.num_learning));
  for (auto& set : actions) {
    for (auto& a : set) a = static_cast<int32_t>(rng.Below(static_cast<uint32_t>(spec.num_actions)));
  }
  int k = 0;
  for (auto _ : state) {
    env->Step(actions[k++ % kActionSets]);
    benchmark::DoNotOptimize(env->Observations().data());
  }
  state.SetItemsProcessed(state.iterations() * num_envs);
  state.counters["env_steps_per_s_per_thread"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * num_envs / threads, benchmark::Counter::kIsRate);
}

BENCHMARK(BM_UsvPursuitStep)->Args({250, 1})->Args({250, 2})->Args({256, 1})->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
