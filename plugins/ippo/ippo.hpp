// IPPO: independent PPO with one actor and one critic shared by every learning agent, per-agent
// rewards, GAE with masks for terminated agents and bootstrapping on time-limit truncation.
// Defaults are the paper's Table I.
#pragma once

#include <memory>
#include <vector>

#include "actor_critic.hpp"
#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/nn/optim.hpp"

namespace prefmarl::ippo {

class Ippo final : public Algorithm {
 public:
  explicit Ippo(const Params& params);
  static ParamSpecs Specs();

  TrainSummary Train(Environment& env, const TrainOptions& options) override;
  std::shared_ptr<Policy> CurrentPolicy() override;
  void SaveCheckpoint(const std::string& path) const override;
  void LoadCheckpoint(const std::string& path) override;

 private:
  struct Settings {
    float actor_lr, critic_lr, clip, entropy_coef, value_coef, gae_lambda, gamma, max_grad_norm;
    int64_t batch_size, minibatch_size;
    int epochs;
    bool normalize_advantages, linear_lr;
    int64_t freeze_actor_steps;
    std::string init_from;
    uint64_t init_seed;
  };
  struct IterationStats;

  void Rollout(Environment& env, int steps, IterationStats& stats, const TrainOptions& options);
  void Update(IterationStats& stats, uint64_t shuffle_seed, bool train_actor);
  // With several ranks: scales this rank's gradients by `share` (its rows / the minibatch's) and
  // sums them over the ranks, so every rank holds the gradient of the whole minibatch's mean loss.
  void SumGradients(float share, IterationStats& stats);
  // With several ranks: the iteration's episode counts summed and the loss diagnostics averaged
  // over the ranks (`share` as above), for rank 0's metrics.
  void ReduceStats(double share, IterationStats& stats);
  // With several ranks: throws Error when a rank's parameters differ from rank 0's (checksums).
  void CheckRanksAgree();
  void EnsureBuffers(const EnvironmentSpec& spec, int steps);
  // Builds the networks, optimisers and policy once the sizes are known (from the parameters,
  // or from the first environment when they are 0).
  void EnsureNetworks(int obs_size, int num_actions);
  // Sets the policy's weights (actor and critic) to those of a policy file.
  void LoadPolicyWeights(const std::string& path);

  Settings settings_;
  NetworkShape shape_;
  std::shared_ptr<ActorCritic> networks_;
  std::shared_ptr<IppoPolicy> policy_;
  nn::AdamOptions adam_options_;
  std::unique_ptr<nn::Adam> actor_adam_, critic_adam_;
  Communicator* comm_ = &ThisProcessOnly();     // the ranks of the current Train(); not owned
  std::vector<nn::Parameter*> all_parameters_;  // actor's then critic's, listed once (no allocation per step)
  std::vector<float> gradient_buffer_;          // every gradient, packed for one allreduce
  int64_t env_steps_ = 0;
  int64_t iteration_ = 0;

  // Rollout storage, time-major [T][K] with K = games x learning agents; sized once.
  int steps_ = 0, slots_ = 0, obs_size_ = 0;
  std::vector<float> obs_, log_probs_, values_, rewards_, truncated_values_, bootstrap_, advantages_, returns_;
  std::vector<int32_t> actions_;
  std::vector<uint8_t> valid_, terminal_, truncated_;
  // Minibatch gather buffers and the shuffled sample order.
  std::vector<int32_t> sample_order_, mb_actions_;
  std::vector<float> mb_obs_, mb_old_log_probs_, mb_advantages_, mb_returns_;
  std::vector<double> mb_ratios_, mb_kl_;  // per-sample diagnostics
  std::vector<float> step_rewards_;
  std::vector<int32_t> step_actions_;
  // One inference tape per thread: the rollout runs the networks on parts of the batch at once.
  std::vector<std::unique_ptr<nn::Tape>> inference_tapes_;
  nn::Tape train_tape_{nn::Tape::Mode::kTrain};
};

}  // namespace prefmarl::ippo
