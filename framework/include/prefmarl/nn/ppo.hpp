// The PPO objective of an actor and a critic on one minibatch, written once for the IPPO plugin,
// the benchmarks and the allocation test.
#pragma once

#include <span>

#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::nn {

// One minibatch, rows x obs_size observations and one value per row of the rest. The caller owns
// the memory; it must stay unchanged until Backward() has run.
struct PpoBatch {
  const float* observations = nullptr;
  int rows = 0, obs_size = 0;
  std::span<const int32_t> actions;
  const float* old_log_probs = nullptr;
  const float* advantages = nullptr;
  const float* returns = nullptr;
};

struct PpoCoefficients {
  float clip = 0.2f;     // ratio clip
  float entropy = 0.01f; // entropy bonus
  float value = 0.5f;    // value loss weight (the value loss is 0.5 * mean squared error)
};

// The nodes of the objective, for the update (loss) and the diagnostics (the rest, 1 x 1 but
// log_prob, which is rows x 1).
struct PpoTerms {
  Var loss;        // -surrogate - entropy_coef * entropy + value_coef * value_loss
  Var log_prob;    // log pi(action | observation) under the current actor
  Var surrogate;   // mean clipped surrogate
  Var entropy;     // mean entropy of the action distributions
  Var value_loss;  // 0.5 * mean squared error of the critic to the returns
};

PpoTerms PpoObjective(Tape& tape, Mlp& actor, Mlp& critic, const PpoBatch& batch, const PpoCoefficients& c);

}  // namespace prefmarl::nn
