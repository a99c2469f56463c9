// One PPO minibatch of IPPO's shapes and its update step, shared by the IPPO allocation test and
// the NN benchmark so that both measure the same computation. Header-only: the benchmark program
// includes it without linking the test support library.
#pragma once

#include <cmath>
#include <vector>

#include "ppo_objective.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/optim.hpp"
#include "prefmarl/testing/nn_problems.hpp"

namespace prefmarl::testing {

// Actor and critic 54-64-64-{3,1}, Table I learning rates; the step is forward, backward,
// gradient clipping, Adam.
struct PpoProblem {
  explicit PpoProblem(int rows)
      : rows(rows),
        actor({54, 64, 64, 3}, nn::Activation::kTanh),
        critic({54, 64, 64, 1}, nn::Activation::kTanh),
        adam({.epsilon = 1e-5f}),
        obs(RandomMatrix(rows, 54, 2)),
        old_log_probs(RandomMatrix(rows, 1, 3).array() * 0.1f - 1.1f),
        advantages(RandomMatrix(rows, 1, 4)),
        returns(RandomMatrix(rows, 1, 5)),
        actions(static_cast<std::size_t>(rows)) {
    Rng rng(1);
    actor.Init(rng, std::sqrt(2.0f), 0.01f);
    critic.Init(rng, std::sqrt(2.0f), 1.0f);
    adam.AddGroup(actor.Parameters(), 5e-4f);
    adam.AddGroup(critic.Parameters(), 1e-3f);
    for (int i = 0; i < rows; ++i) actions[static_cast<std::size_t>(i)] = i % 3;
  }

  // Returns the loss node (valid until the next Step()).
  nn::Var Step() {
    tape.Reset();
    adam.ZeroGrad();
    const ippo::PpoBatch batch{obs.data(), rows, 54, actions, old_log_probs.data(), advantages.data(), returns.data()};
    const nn::Var loss = ippo::PpoObjective(tape, actor, critic, batch, {0.2f, 0.01f, 1.0f}).loss;
    tape.Backward(loss);
    adam.ClipGradNorm(0.5f);
    adam.Step();
    return loss;
  }

  int rows;
  nn::Mlp actor, critic;
  nn::Adam adam;
  nn::Matrix obs, old_log_probs, advantages, returns;
  std::vector<int32_t> actions;
  nn::Tape tape;
};

}  // namespace prefmarl::testing
