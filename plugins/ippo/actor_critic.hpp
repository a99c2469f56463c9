// The networks of IPPO: one actor and one critic shared by all learning agents (parameter
// sharing), both MLPs over the agent's observation, and the policy component that acts with the
// actor.
#pragma once

#include <memory>
#include <vector>

#include "prefmarl/core/params.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/nn/modules.hpp"

namespace prefmarl::ippo {

// Sizes shared by the algorithm and the policy component (so a checkpoint recreates the policy).
struct NetworkShape {
  int obs_size = 54;
  int num_actions = 3;
  std::vector<int> hidden = {64, 64};
  nn::Activation activation = nn::Activation::kTanh;
};

ParamSpecs NetworkParamSpecs();
NetworkShape NetworkShapeFrom(const Params& params);

struct ActorCritic {
  explicit ActorCritic(const NetworkShape& shape);
  NetworkShape shape;
  nn::Mlp actor;   // obs -> logits
  nn::Mlp critic;  // obs -> value
};

// Samples (or, greedy, takes the most likely) action of each row of `logits` (rows x A) for the
// rows with alive[row]; rng_of_row(row) gives the stream to sample from, the same stream for each
// consecutive group of rows_per_stream rows (the agents of one game). Writes -1 elsewhere and the
// chosen action's log-probability into log_probs (when not empty). Rows run on the kernels'
// threads, one group at a time per thread.
template <typename RngOfRow>
void ChooseActions(const nn::MatrixMap& logits, std::span<const uint8_t> alive, bool greedy, int rows_per_stream,
                   RngOfRow&& rng_of_row, std::span<int32_t> actions, std::span<float> log_probs);

// The `ippo` policy: the actor of an IPPO checkpoint, acting on any environment whose
// observation size and action count match.
class IppoPolicy final : public Policy {
 public:
  explicit IppoPolicy(const Params& params);
  // Shares the networks of a training run (the algorithm's CurrentPolicy()).
  explicit IppoPolicy(std::shared_ptr<ActorCritic> networks);
  void SaveState(h5::Group& group) const override;
  void LoadState(const h5::Group& group) override;
  ActorCritic& Networks() { return *networks_; }

 protected:
  void DoAct(Environment& env, bool greedy, std::span<int32_t> actions) override;

 private:
  std::shared_ptr<ActorCritic> networks_;
  nn::Tape tape_{nn::Tape::Mode::kInference};
};

}  // namespace prefmarl::ippo

#include "actor_critic_inl.hpp"
