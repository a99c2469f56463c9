// `prefmarl fit-reward --episodes E.h5 --labels L.jsonl --model NAME [--level agent|team] [--noise P]
// [--seed S] [--ensemble K] [--bootstrap] [--distill-from TEACHER.h5] [--set key=value ...] --out DIR
// [--resume]`: trains a reward model (or an ensemble of K) with the Bradley-Terry loss, or distils a
// teacher model into it (the framework's FitRewardStage), and writes a run folder.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/stage_commands.hpp"

namespace prefmarl::cli {
namespace {

struct FitRewardArgs {
  FitRewardFlags flags;
  std::string out;
  bool resume = false;
  bool json = false;
};

void FitReward(FitRewardArgs& args) {
  FitRewardOptions options = FitRewardOptionsFrom(args.flags, LoadedRegistry());
  options.out_dir = args.out;
  options.resume = args.resume;
  const FitRewardSummary summary = FitRewardStage(options);
  if (args.json) {
    nlohmann::ordered_json j = summary.training.ToJson();
    j["model_path"] = summary.model_path;
    j["criterion"] = summary.criterion;
    if (!summary.members.empty()) j["members"] = summary.MembersJson();
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << summary.BriefReport() << "\n";
  }
}

const CommandRegistration kFitReward("fit-reward", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("fit-reward", "Train a reward model on labelled episodes (Bradley-Terry)");
  auto args = std::make_shared<FitRewardArgs>();
  cmd->add_option("--episodes", args->flags.episodes, "Episode dataset (HDF5)")->required();
  cmd->add_option("--labels", args->flags.labels, "Label records of one criterion (JSON Lines)")->required();
  cmd->add_option("--model", args->flags.model, "Reward model: gnn_gru, team_level, lstm, ...")->required();
  cmd->add_option("--level", args->flags.level, "Feedback level: agent or team (default: the model's)")
      ->check(CLI::IsMember({"agent", "team"}));
  cmd->add_option("--noise", args->flags.noise, "Label noise in [0, 1] (training split only)")->capture_default_str();
  cmd->add_option("--seed", args->flags.seed, "Seed of noise, validation carve-out, batch order and weights")
      ->capture_default_str()
      ->check(SeedValidator());
  cmd->add_option("--ensemble", args->flags.ensemble,
                  "Train an ensemble of K models, member k with seed + k, into one model file (default 1: one "
                  "model); it scores with the members' mean");
  cmd->add_flag("--bootstrap", args->flags.bootstrap,
                "Train each model on a bootstrap resample of the training episodes");
  cmd->add_option("--distill-from", args->flags.distill_from,
                  "Fit the model to this reward model's standardised rewards of the labelled episodes instead of to "
                  "the labels (a smaller model for fine-tuning's online pass); the labels still split and score");
  std::string training_keys;
  for (const auto& spec : RewardTrainingSpecs()) training_keys += (training_keys.empty() ? "" : ", ") + spec.name;
  cmd->add_option("--set", args->flags.overrides,
                  "key=value: a training option (" + training_keys + ") or a model parameter")
      ->check(OverrideValidator());
  cmd->add_option("--out", args->out, "Run folder to create")->required();
  cmd->add_flag("--resume", args->resume,
                "Fit the unfinished run of --out (stopped or failed) again from the start, same settings");
  cmd->add_flag("--json", args->json, "Print a JSON summary");
  cmd->callback([args] { FitReward(*args); });
});

}  // namespace
}  // namespace prefmarl::cli
