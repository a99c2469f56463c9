// The PPO objective of an actor and a critic on one minibatch, and the clipped-surrogate operation
// it is built from: IPPO's own loss, on the NN core's tape (nn/tape.hpp). Built into the internal
// library prefmarl_ippo_objective, which the ippo plugin, its tests and bench_nn link.
#pragma once

#include <cstdint>
#include <span>

#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/tape.hpp"

namespace prefmarl::ippo {

// PPO's clipped surrogate per sample (n x 1): min(ratio * A, clip(ratio, 1 - clip, 1 + clip) * A)
// with ratio = exp(log_prob - old_log_prob). log_prob, old_log_prob and advantage are n x 1 (the
// last two usually constants); a shape mismatch throws prefmarl::Error naming the operand and its
// shape. Maximise its mean (minimise the negative).
nn::Var PpoClipSurrogate(nn::Var log_prob, nn::Var old_log_prob, nn::Var advantage, float clip);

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
  nn::Var loss;        // -surrogate - entropy_coef * entropy + value_coef * value_loss
  nn::Var log_prob;    // log pi(action | observation) under the current actor
  nn::Var surrogate;   // mean clipped surrogate
  nn::Var entropy;     // mean entropy of the action distributions
  nn::Var value_loss;  // 0.5 * mean squared error of the critic to the returns
};

PpoTerms PpoObjective(nn::Tape& tape, nn::Mlp& actor, nn::Mlp& critic, const PpoBatch& batch, const PpoCoefficients& c);

}  // namespace prefmarl::ippo
