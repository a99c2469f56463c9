// The fine-tuning stage (paper section IV-C, eq. 6): a trained policy continues training on the
// environment's reward plus lambda times a learned reward. What `prefmarl finetune`, `reproduce`
// and bench_finetune run.
//
// The config is a training config (train_stage.hpp; configs/finetune.yaml is the paper's) with
// one more section:
//   finetune: {policy: FILE.h5, reward_model: FILE.h5, lambda: L, reward_member: -1}
// With an ensemble's file (reward_ensemble.hpp) the learned reward is the members' mean, at K times
// one model's online cost, and standardised with the ensemble's scale; reward_member k >= 0 uses
// member k alone (its own scale), at one model's cost.
// The reward model runs online beside the environment batch (LearnedRewardHook): at the step where
// learning agent i's trajectory ends (termination or truncation, also when it dies early) the algorithm
// receives r + lambda * (R - mean) / std for it, mean and std those stored with the model, so
// lambda means the same for every model and criterion. The algorithm starts from the policy
// (its `init_from` parameter is set to finetune.policy) and its own settings decide the rest,
// e.g. IPPO's `freeze_actor_steps` for the critic warm-up (paper: 2M steps, then 10M). The result
// is scored under every evaluator of the config beside the starting policy on the same episodes.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/params.hpp"
#include "prefmarl/stages/train_stage.hpp"

namespace prefmarl {

struct FinetuneOptions {
  // A training config with a `finetune` section, overrides applied.
  YAML::Node config;
  std::string source = "config";  // names the config in messages
  std::string run_dir;            // "" = <runs_dir>/<name> of the config
  bool resume = false;
  // The ranks fine-tuning together, data-parallel (TrainStageOptions::communicator; not owned,
  // null = this process alone); each rank runs the learned reward on its own games.
  Communicator* communicator = nullptr;
  // Where the components come from, the reward model's and the training run's (not owned;
  // null = LoadedRegistry(), the built-in components and every plugin found).
  Registry* registry = nullptr;
};

struct FinetuneSummary {
  TrainStageSummary train;  // the run, with the starting policy as its baseline
  std::string policy;       // the starting policy
  std::string reward_model;
  int reward_member = -1;  // -1: the whole model (an ensemble's mean)
  double lambda = 0.0;
};

// The weight of the learned reward, declared once: the `finetune` section's `lambda`, and with its
// default and range the --lambda of `prefmarl finetune` and of a sweep's runs, and reproduce's
// finetune.lambda and sweep.lambdas.
ParamSpec LambdaSpec();
// Where the learned reward is paid (`delivery`: terminal or potential, RewardDelivery) and the
// potential's discount (`discount`), declared once: the `finetune` section's keys and reproduce's
// finetune.delivery / finetune.discount.
ParamSpec DeliverySpec();
ParamSpec DiscountSpec();

// The `finetune` section's keys.
ParamSpecs FinetuneSectionSpecs();

// Checks the section (a missing policy or reward model file, a negative lambda, a reward model
// made for another environment are ConfigError/FileError naming the key and value) before any
// file is written, then runs the training stage with the learned reward.
FinetuneSummary RunFinetuneStage(const FinetuneOptions& options);

}  // namespace prefmarl
