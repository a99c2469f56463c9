#include "prefmarl/nn/ppo.hpp"

namespace prefmarl::nn {

PpoTerms PpoObjective(Tape& tape, Mlp& actor, Mlp& critic, const PpoBatch& batch, const PpoCoefficients& c) {
  PpoTerms terms;
  const Var x = tape.Constant(batch.observations, batch.rows, batch.obs_size);
  const Var logits = actor.Forward(tape, x);
  terms.log_prob = CategoricalLogProb(logits, batch.actions);
  terms.entropy = Mean(CategoricalEntropy(logits));
  terms.surrogate = Mean(PpoClipSurrogate(terms.log_prob, tape.Constant(batch.old_log_probs, batch.rows, 1),
                                          tape.Constant(batch.advantages, batch.rows, 1), c.clip));
  terms.value_loss =
      Scale(MeanSquaredError(critic.Forward(tape, x), tape.Constant(batch.returns, batch.rows, 1)), 0.5f);
  terms.loss = Scale(terms.surrogate, -1.0f) + Scale(terms.entropy, -c.entropy) + Scale(terms.value_loss, c.value);
  return terms;
}

}  // namespace prefmarl::nn
