// NN core benchmarks (docs/nn.md, docs/benchmarks.md):
//   (a) Eigen's plain matrix products with the shapes of one PPO minibatch step, the reference;
//   (b) one PPO minibatch step of actor and critic MLPs 54-64-64-{3,1} on 6,250 rows: forward,
//       backward and Adam; its FLOP/s over the same products, as a share of (a);
//   (c) one Bradley-Terry training step of a GRU reward model: 64 episodes x 5 agents x 300
//       steps, input 57, hidden 64, terminal MLP head, (good, poor) pairs within each episode;
//       its episodes/s and FLOP/s over the GRU's matrix products;
//   (d) the same matrix products as (c), step by step (320 rows) through the NN core's affine
//       layer without the gates, the steps shared out over the threads: the product rate on (c)'s
//       shapes, which (c)'s FLOP/s is measured against;
//   plus the inference paths (policy on 1,250 rows, one GRU step for 250 envs x 5 agents).
// The argument of (b), (c), (d) and the inference benchmarks is the NN core's thread count.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "ppo_problem.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/optim.hpp"
#include "prefmarl/nn/recurrent.hpp"
#include "prefmarl/testing/nn_problems.hpp"

namespace prefmarl::nn {
namespace {

using prefmarl::testing::RandomMatrix;

constexpr int kPpoRows = 6250, kObs = 54, kHiddenPpo = 64;
constexpr int kEpisodes = 64, kAgents = 5, kSteps = 300, kRewardInput = 57, kRewardHidden = 64;

// Layer shapes (in, out) of the actor and the critic.
const std::vector<std::pair<int, int>>& PpoLayers() {
  static const std::vector<std::pair<int, int>> layers{{kObs, kHiddenPpo}, {kHiddenPpo, kHiddenPpo}, {kHiddenPpo, 3},
                                                       {kObs, kHiddenPpo}, {kHiddenPpo, kHiddenPpo}, {kHiddenPpo, 1}};
  return layers;
}

// Flops of the matrix products of one step: forward and weight gradient of every layer, input
// gradient of all but the first layer of each network.
double PpoStepFlops() {
  double flops = 0.0;
  for (std::size_t i = 0; i < PpoLayers().size(); ++i) {
    const auto [in, out] = PpoLayers()[i];
    flops += 2.0 * 2.0 * kPpoRows * in * out;
    if (i % 3 != 0) flops += 2.0 * kPpoRows * in * out;
  }
  return flops;
}

// Flops of the GRU's matrix products in one Bradley-Terry step of (c): forward, the input
// projection (rows x input by input x 3 hidden) and the recurrent one (rows x hidden by hidden x 3
// hidden); backward, the gradient of the state through the recurrent weights and both weight
// gradients (the inputs are constants: no input gradient). The head's products, on one row per
// agent, are under 0.1 % and not counted.
double GruStepFlops() {
  const double rows = static_cast<double>(kSteps) * kEpisodes * kAgents, gates = 3.0 * kRewardHidden;
  const double input = 2.0 * rows * kRewardInput * gates, recurrent = 2.0 * rows * kRewardHidden * gates;
  return 2.0 * input + 3.0 * recurrent;
}

void BM_EigenPpoProducts(benchmark::State& state) {
  struct Layer {
    Matrix x, w, y, dy, dw, dx;
  };
  std::vector<Layer> layers;
  uint64_t seed = 1;
  for (const auto& [in, out] : PpoLayers()) {
    layers.push_back({RandomMatrix(kPpoRows, in, seed++), RandomMatrix(out, in, seed++), Matrix(kPpoRows, out),
                      RandomMatrix(kPpoRows, out, seed++), Matrix(out, in), Matrix(kPpoRows, in)});
  }
  for (auto _ : state) {
    for (std::size_t i = 0; i < layers.size(); ++i) {
      Layer& l = layers[i];
      l.y.noalias() = l.x * l.w.transpose();
      l.dw.noalias() = l.dy.transpose() * l.x;
      if (i % 3 != 0) l.dx.noalias() = l.dy * l.w;
      benchmark::DoNotOptimize(l.y.data());
      benchmark::DoNotOptimize(l.dw.data());
      benchmark::DoNotOptimize(l.dx.data());
    }
    benchmark::ClobberMemory();
  }
  state.counters["FLOP/s"] = benchmark::Counter(PpoStepFlops(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_EigenPpoProducts)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PpoMinibatchStep(benchmark::State& state) {
  SetNumThreads(static_cast<int>(state.range(0)));
  prefmarl::testing::PpoProblem ppo(kPpoRows);
  const auto step = [&] { benchmark::DoNotOptimize(ppo.tape.Value(ppo.Step()).data()); };
  step();  // warm-up: the tape's buffers grow to their final size
  for (auto _ : state) step();
  state.counters["FLOP/s"] = benchmark::Counter(PpoStepFlops(), benchmark::Counter::kIsIterationInvariantRate);
  SetNumThreads(0);
}
BENCHMARK(BM_PpoMinibatchStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GruBradleyTerryStep(benchmark::State& state) {
  SetNumThreads(static_cast<int>(state.range(0)));
  constexpr int kSequences = kEpisodes * kAgents;
  Gru gru(kRewardInput, kRewardHidden);
  Mlp head({kRewardHidden, kRewardHidden, 1}, Activation::kTanh);
  Rng rng(6);
  gru.Init(rng);
  head.Init(rng, std::sqrt(2.0f), 1.0f);
  std::vector<Parameter*> params = gru.Parameters();
  for (Parameter* p : head.Parameters()) params.push_back(p);
  Adam adam;
  adam.AddGroup(params, 1e-3f);
  // Time-major inputs; each agent's episode ends at its own step (between 150 and 300).
  const Matrix x = RandomMatrix(kSteps * kSequences, kRewardInput, 7);
  Matrix mask = Matrix::Ones(kSteps * kSequences, 1);
  for (int s = 0; s < kSequences; ++s) {
    const int length = 150 + static_cast<int>(rng.Below(151));
    for (int t = length; t < kSteps; ++t) mask(t * kSequences + s, 0) = 0.0f;
  }
  const Matrix h0 = Matrix::Zero(kSequences, kRewardHidden);
  std::vector<int32_t> good, poor;  // agent-level pairs within each episode
  for (int e = 0; e < kEpisodes; ++e) {
    for (int a = 0; a + 1 < kAgents; ++a) {
      good.push_back(e * kAgents + a);
      poor.push_back(e * kAgents + a + 1);
    }
  }
  Tape tape;
  const auto step = [&] {
    tape.Reset();
    adam.ZeroGrad();
    const Var states = gru.Sequence(tape, tape.Constant(x), tape.Constant(h0), tape.Constant(mask), kSteps);
    const Var terminal = SliceRows(states, (kSteps - 1) * kSequences, kSequences);
    const Var loss = BradleyTerryLoss(head.Forward(tape, terminal), good, poor);
    tape.Backward(loss);
    adam.Step();
    benchmark::DoNotOptimize(tape.Value(loss).data());
  };
  step();
  for (auto _ : state) step();
  state.counters["FLOP/s"] = benchmark::Counter(GruStepFlops(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["episodes/s"] = benchmark::Counter(kEpisodes, benchmark::Counter::kIsIterationInvariantRate);
  SetNumThreads(0);
}
BENCHMARK(BM_GruBradleyTerryStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GruStepProducts(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  SetNumThreads(threads);
  constexpr int kSequences = kEpisodes * kAgents, kGates = 3 * kRewardHidden;
  // Per step of (c), the input and recurrent projections of its 320 rows as two affine layers;
  // their backward pass computes both weight gradients and the gradient of the previous states:
  // the five products of GruStepFlops, on the shapes the recurrence multiplies, without the gates.
  // The steps are shared out over the threads, each with its own tape and weights, so that no
  // product is handed from thread to thread (as the GRU splits its rows once per sequence).
  struct Block {
    Parameter w_ih, w_hh, b_ih, b_hh, previous;
    Tape tape;
  };
  std::vector<Block> blocks(static_cast<std::size_t>(threads));
  for (Block& b : blocks) {
    b.w_ih.value = RandomMatrix(kGates, kRewardInput, 12);
    b.w_hh.value = RandomMatrix(kGates, kRewardHidden, 13);
    b.b_ih.value = RandomMatrix(1, kGates, 14);
    b.b_hh.value = RandomMatrix(1, kGates, 15);
    b.previous.value = RandomMatrix(kSequences, kRewardHidden, 16);
  }
  const Matrix x = RandomMatrix(kSequences, kRewardInput, 17);
  const auto step = [&] {
    ParallelChunks(threads, [&](int c) {
      Block& b = blocks[static_cast<std::size_t>(c)];
      for (int t = kSteps * c / threads; t < kSteps * (c + 1) / threads; ++t) {
        b.tape.Reset();
        const Var input = Affine(b.tape.Constant(x), b.tape.Param(b.w_ih), b.tape.Param(b.b_ih));
        const Var recurrent = Affine(b.tape.Param(b.previous), b.tape.Param(b.w_hh), b.tape.Param(b.b_hh));
        const Var loss = Sum(input) + Sum(recurrent);
        b.tape.Backward(loss);
        benchmark::DoNotOptimize(b.tape.Value(loss).data());
      }
    });
  };
  step();
  for (auto _ : state) step();
  state.counters["FLOP/s"] = benchmark::Counter(GruStepFlops(), benchmark::Counter::kIsIterationInvariantRate);
  SetNumThreads(0);
}
BENCHMARK(BM_GruStepProducts)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PolicyInference(benchmark::State& state) {
  SetNumThreads(static_cast<int>(state.range(0)));
  Mlp actor({kObs, kHiddenPpo, kHiddenPpo, 3}, Activation::kTanh);
  Rng rng(8);
  actor.Init(rng, std::sqrt(2.0f), 0.01f);
  const Matrix obs = RandomMatrix(1250, kObs, 9);
  Tape tape(Tape::Mode::kInference);
  const auto step = [&] {
    tape.Reset();
    benchmark::DoNotOptimize(tape.Value(actor.Forward(tape, tape.Constant(obs))).data());
  };
  step();
  for (auto _ : state) step();
  SetNumThreads(0);
}
BENCHMARK(BM_PolicyInference)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_GruOnlineStep(benchmark::State& state) {
  SetNumThreads(static_cast<int>(state.range(0)));
  Gru gru(kRewardInput, kRewardHidden);
  Rng rng(10);
  gru.Init(rng);
  const Matrix x = RandomMatrix(250 * kAgents, kRewardInput, 11);
  Matrix h = Matrix::Zero(250 * kAgents, kRewardHidden);
  Tape tape(Tape::Mode::kInference);
  const auto step = [&] {
    tape.Reset();
    h = tape.Value(gru.Step(tape, tape.Constant(x), tape.Constant(h)));
    benchmark::DoNotOptimize(h.data());
  };
  step();
  for (auto _ : state) step();
  SetNumThreads(0);
}
BENCHMARK(BM_GruOnlineStep)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace prefmarl::nn

BENCHMARK_MAIN();
