// The stages that `prefmarl train`, `prefmarl finetune` and `prefmarl fit-reward` run, made from
// those commands' flags: one translation, shared by the CLI and by `prefmarl sweep` (sweep.hpp),
// so that a run of a sweep is exactly the command given the same flags.
//
// Each function loads and checks what the flags name the way the command does (a config file that
// does not parse, an override without '=', are ConfigError naming them) and leaves the output
// folder, resume and communicator to the caller.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/finetune.hpp"
#include "prefmarl/stages/train_stage.hpp"

namespace prefmarl {

// `prefmarl train --config FILE [--set key=value ...]`
struct TrainFlags {
  std::string config;                  // the experiment config (train_stage.hpp)
  std::vector<std::string> overrides;  // --set key=value, applied in order
};
// The config loaded, the overrides applied; source names the file.
TrainStageOptions TrainStageOptionsFrom(const TrainFlags& flags);

// `prefmarl finetune [--config FILE] [--policy P.h5] [--reward-model RM.h5] [--lambda L] [--member K] [--set ...]`
struct FinetuneFlags {
  std::string config = "configs/finetune.yaml";
  std::string policy, reward_model;    // "" = the config's finetune.policy / finetune.reward_model
  std::optional<double> lambda;        // none = the config's finetune.lambda
  std::optional<int> member;           // none = the config's finetune.reward_member
  std::vector<std::string> overrides;  // --set key=value of the config, applied before the flags
};
// The config loaded, the overrides applied, the flags written into its `finetune` section.
FinetuneOptions FinetuneOptionsFrom(const FinetuneFlags& flags);

// `prefmarl fit-reward --episodes E.h5 --labels L.jsonl --model NAME [--level agent|team]
//  [--noise P] [--seed S] [--ensemble K] [--bootstrap] [--distill-from M.h5] [--set key=value ...]`
struct FitRewardFlags {
  std::string episodes, labels, model;
  std::string level;  // "" = the model's feedback_level
  double noise = 0.0;
  uint64_t seed = 1;
  // The training options `ensemble` and `bootstrap` as flags, over a --set of the same key.
  std::optional<int> ensemble;
  bool bootstrap = false;
  std::string distill_from;  // FitRewardOptions::distill_from
  // key=value: a training option (a key of RewardTrainingSpecs()) goes to the training, a
  // parameter of the model to the model.
  std::vector<std::string> overrides;
};
// The overrides split and checked: a key that is neither is refused naming every training option
// and every parameter of the model, a training option's type and range as ConfigError naming
// "--set"; the model parameters' values are checked by FitRewardStage. The model's parameters are
// those `registry` declares, and the options' registry is `registry`.
FitRewardOptions FitRewardOptionsFrom(const FitRewardFlags& flags, Registry& registry);

}  // namespace prefmarl
