// A warmed-up training step (forward, backward, clipping, Adam) and an inference step allocate no
// heap memory, counted by replacing malloc (support/allocation_counter.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "prefmarl/nn/bf16.hpp"
#include "prefmarl/nn/episode_batch.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/optim.hpp"
#include "support/allocation_counter.hpp"
#include "prefmarl/testing/nn_problems.hpp"

namespace prefmarl::nn {
namespace {

using prefmarl::testing::AllocationsOfWarmedStep;
using prefmarl::testing::g_allocations;
using prefmarl::testing::g_counting;
using prefmarl::testing::RandomMatrix;

TEST(Allocation, CountsAnAllocation) {
  // The counter itself works (else the zero below would prove nothing).
  g_allocations = 0;
  g_counting = true;
  std::vector<float>* v = new std::vector<float>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(Allocation, WarmedPolicyStepAllocatesNothing) {
  // An actor-critic update of IPPO's shapes (a policy-gradient loss weighted by advantages, the
  // entropy, a value loss; clipping, Adam) on 1024 rows: enough for the kernels to split over
  // threads. IPPO's own PPO step is checked in tests/ippo.
  constexpr int kRows = 1024, kObs = 54;
  Mlp actor({kObs, 64, 64, 3}, Activation::kTanh), critic({kObs, 64, 64, 1}, Activation::kTanh);
  Rng rng(1);
  actor.Init(rng, std::sqrt(2.0f), 0.01f);
  critic.Init(rng, std::sqrt(2.0f), 1.0f);
  Adam adam({.epsilon = 1e-5f});
  adam.AddGroup(actor.Parameters(), 5e-4f);
  adam.AddGroup(critic.Parameters(), 1e-3f);
  const Matrix obs = RandomMatrix(kRows, kObs, 2), advantages = RandomMatrix(kRows, 1, 3),
               returns = RandomMatrix(kRows, 1, 4);
  std::vector<int32_t> actions(kRows);
  for (int i = 0; i < kRows; ++i) actions[i] = i % 3;
  Tape tape;
  const auto step = [&] {
    tape.Reset();
    adam.ZeroGrad();
    const Var x = tape.Constant(obs);
    const Var logits = actor.Forward(tape, x);
    const Var policy = Mean(MulColumn(CategoricalLogProb(logits, actions), tape.Constant(advantages)));
    const Var loss = Scale(policy, -1.0f) + Scale(Mean(CategoricalEntropy(logits)), -0.01f) +
                     MeanSquaredError(critic.Forward(tape, x), tape.Constant(returns));
    tape.Backward(loss);
    adam.ClipGradNorm(0.5f);
    adam.Step();
  };
  EXPECT_EQ(AllocationsOfWarmedStep(step), 0);
  // The rollout path: an inference tape.
  Tape rollout(Tape::Mode::kInference);
  const Matrix batch = RandomMatrix(1250, kObs, 6);
  const auto act = [&] {
    rollout.Reset();
    actor.Forward(rollout, rollout.Constant(batch));
  };
  EXPECT_EQ(AllocationsOfWarmedStep(act), 0);
}

TEST(Allocation, WarmedRewardModelStepAllocatesNothing) {
  // A reward model's Bradley-Terry step over an episode batch: a graph of the agents per state,
  // packed time-major (nn/episode_batch.hpp) into a GRU and an LSTM, a head at each agent's last
  // step that also reads the inputs' maxima over its steps. The layout is rebuilt inside the step,
  // as DoScore does.
  constexpr int kEpisodes = 16, kAgents = 4, kInput = 12, kHidden = 32;
  GraphLayer graph(6, 2, {16}, kInput, Activation::kRelu, Aggregation::kSum);
  Gru gru(2 * kInput, kHidden);
  Lstm lstm(2 * kInput, kHidden);
  Mlp head({kHidden + 2 * kInput, 16, 1}, Activation::kTanh);
  Rng rng(7);
  graph.Init(rng);
  gru.Init(rng);
  lstm.Init(rng);
  head.Init(rng, 1.0f, 1.0f);
  std::vector<Parameter*> params = graph.Parameters();
  for (Module* m : std::vector<Module*>{&gru, &lstm, &head}) {
    for (Parameter* p : m->Parameters()) params.push_back(p);
  }
  Adam adam;
  adam.AddGroup(params, 1e-3f);
  // Episodes of 14-20 steps; every third agent stops acting halfway.
  std::vector<std::vector<int8_t>> actions(kEpisodes);
  int states = 0;
  for (int b = 0; b < kEpisodes; ++b) {
    const int length = 20 - b % 7;
    states += length + 1;
    actions[b].assign(static_cast<std::size_t>(length) * kAgents, 1);
    for (int i = 0; i < kAgents; ++i) {
      if ((b * kAgents + i) % 3 != 0) continue;
      for (int t = length / 2; t < length; ++t) actions[b][static_cast<std::size_t>(t) * kAgents + i] = -1;
    }
  }
  // One fully connected graph of the agents per state.
  std::vector<int32_t> receivers, senders;
  for (int g = 0; g < states; ++g) {
    for (int i = 0; i < kAgents; ++i) {
      for (int j = 0; j < kAgents; ++j) {
        if (i == j) continue;
        receivers.push_back(g * kAgents + i);
        senders.push_back(g * kAgents + j);
      }
    }
  }
  const Matrix nodes = RandomMatrix(states * kAgents, 6, 8);
  const Matrix edges = RandomMatrix(static_cast<int>(receivers.size()), 2, 9);
  const Matrix h0 = Matrix::Zero(kEpisodes * kAgents, kHidden), s0 = Matrix::Zero(kEpisodes * kAgents, 2 * kHidden);
  std::vector<int32_t> good, poor;
  for (int b = 0; b < kEpisodes; ++b) {
    for (int i = 0; i + 1 < kAgents; ++i) {
      good.push_back(b * kAgents + i);
      poor.push_back(b * kAgents + i + 1);
    }
  }
  EpisodeBatch layout;
  Tape tape;
  const auto step = [&] {
    layout.Begin(kAgents);
    for (const auto& a : actions) layout.Add(static_cast<int>(a.size()) / kAgents, a);
    layout.Finish();
    tape.Reset();
    adam.ZeroGrad();
    const Var u = graph.Forward(tape, tape.Constant(nodes), tape.Constant(edges), receivers, senders);
    const Var x = ConcatCols({PackStates(u, layout, 0), PackStates(u, layout, 1)});
    const Var m = layout.Mask(tape);
    const Var h = gru.Sequence(tape, x, tape.Constant(h0), m, layout.Steps());
    const Var s = lstm.Sequence(tape, x, tape.Constant(s0), m, layout.Steps());
    const Var last = LastRows(h, layout) + SliceCols(LastRows(s, layout), 0, kHidden);
    const Var readout = ConcatCols({last, MaxOverSteps(x, layout)});
    tape.Backward(BradleyTerryLoss(head.Forward(tape, readout), good, poor));
    adam.Step();
  };
  EXPECT_EQ(AllocationsOfWarmedStep(step), 0);
  // Online use: one GRU step per environment step, inference only.
  Tape online(Tape::Mode::kInference);
  const Matrix xt = RandomMatrix(1250, 2 * kInput, 10);
  Matrix state = Matrix::Zero(1250, kHidden);
  const auto observe = [&] {
    online.Reset();
    state = online.Value(gru.Step(online, online.Constant(xt), online.Constant(state)));
  };
  EXPECT_EQ(AllocationsOfWarmedStep(observe), 0);
  // The same in bfloat16 products (nn/bf16.hpp) with weights packed once, beside a dense layer.
  if (!Bf16ProductsSupported()) return;
  Bf16Weight w_ih, w_hh, dense;
  w_ih.Pack(gru.WeightIh().value);
  w_hh.Pack(gru.WeightHh().value);
  dense.Pack(RandomMatrix(2 * kInput, 2 * kInput, 11));
  const Matrix dense_bias = RandomMatrix(1, 2 * kInput, 12);
  const auto observe_bf16 = [&] {
    online.Reset();
    const Var x = AffineActivationBf16(online.Constant(xt), dense, online.Constant(dense_bias), Activation::kTanh);
    state = online.Value(gru.StepBf16(online, x, online.Constant(state), Var{}, w_ih, w_hh));
  };
  EXPECT_EQ(AllocationsOfWarmedStep(observe_bf16), 0);
}

}  // namespace
}  // namespace prefmarl::nn
