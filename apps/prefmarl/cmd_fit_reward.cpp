// `prefmarl fit-reward --episodes E.h5 --labels L.jsonl --model NAME [--level agent|team] [--noise P]
// [--seed S] [--set key=value ...] --out DIR`: trains a reward model with the Bradley-Terry loss
// (the framework's FitRewardStage) and writes a run folder.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/reward_training.hpp"

namespace prefmarl::cli {
namespace {

struct FitRewardArgs {
  FitRewardOptions options;
  double noise = 0.0;
  uint64_t seed = 1;
  std::vector<std::string> overrides;
  bool json = false;
};

void FitReward(FitRewardArgs& args) {
  // --set keys the training declares go to the training; every other key to the model, which
  // refuses unknown keys naming the valid ones.
  YAML::Node given(YAML::NodeType::Map);
  ApplyOverrides(given, args.overrides);
  const ParamSpecs training_specs = RewardTrainingSpecs();
  YAML::Node training(YAML::NodeType::Map), model(YAML::NodeType::Map);
  for (const auto& item : given) {
    const std::string key = item.first.as<std::string>();
    bool is_training = false;
    for (const auto& spec : training_specs) is_training = is_training || spec.name == key;
    (is_training ? training : model)[key] = item.second;
  }
  FitRewardOptions options = args.options;
  options.training = RewardTrainingOptionsFrom(Params::Resolve(training_specs, training, "--set"));
  options.training.noise = args.noise;
  options.training.seed = args.seed;
  options.model_params = model;
  const FitRewardSummary summary = FitRewardStage(options);
  if (args.json) {
    nlohmann::ordered_json j = summary.training.ToJson();
    j["model_path"] = summary.model_path;
    j["criterion"] = summary.criterion;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << summary.BriefReport() << "\n";
  }
}

const CommandRegistration kFitReward("fit-reward", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("fit-reward", "Train a reward model on labelled episodes (Bradley-Terry)");
  auto args = std::make_shared<FitRewardArgs>();
  cmd->add_option("--episodes", args->options.episodes_path, "Episode dataset (HDF5)")->required();
  cmd->add_option("--labels", args->options.labels_path, "Label records of one criterion (JSON Lines)")->required();
  cmd->add_option("--model", args->options.model, "Reward model: gnn_gru, team_level, lstm, ...")->required();
  cmd->add_option("--level", args->options.level, "Feedback level: agent or team (default: the model's)")
      ->check(CLI::IsMember({"agent", "team"}));
  cmd->add_option("--noise", args->noise, "Label noise in [0, 1] (training split only)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of noise, validation carve-out, batch order and weights")
      ->capture_default_str()
      ->check(SeedValidator());
  cmd->add_option("--set", args->overrides,
                  "key=value: a training option (max_epochs, patience, batch_episodes, learning_rate, "
                  "final_lr_fraction, max_grad_norm, validation_fraction, threads) or a model parameter");
  cmd->add_option("--out", args->options.out_dir, "Run folder to create")->required();
  cmd->add_flag("--json", args->json, "Print a JSON summary");
  cmd->callback([args] { FitReward(*args); });
});

}  // namespace
}  // namespace prefmarl::cli
