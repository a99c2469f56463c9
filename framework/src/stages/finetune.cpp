#include "prefmarl/stages/finetune.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {
namespace {

// ", member 2 of an ensemble of 5" or ", the mean of an ensemble of 5" for the report; "" for one model.
std::string RewardDescription(const RewardModel& model, int member) {
  const auto* ensemble = dynamic_cast<const RewardEnsemble*>(&model);
  if (!ensemble) return "";
  const std::string size = std::to_string(ensemble->Size());
  return member >= 0 ? ", member " + std::to_string(member) + " of an ensemble of " + size
                     : ", the mean of an ensemble of " + size;
}

}  // namespace

ParamSpec LambdaSpec() {
  return ParamSpec::Double("lambda", 1.0, "weight of the standardised learned reward (eq. 6)").NonNegative().Max(1e6);
}

ParamSpec DeliverySpec() {
  return ParamSpec::String("delivery", "terminal",
                           "where the learned reward is paid: terminal (eq. 6: at the end of each agent's trajectory) "
                           "or potential (the same discounted return as potential-based shaping on the model's "
                           "running prediction, paid at the steps that move it; docs/finetuning.md)")
      .Choices({"terminal", "potential"});
}

ParamSpec DiscountSpec() {
  return ParamSpec::Double("discount", 0.99, "gamma of the potential-based delivery: the algorithm's discount (IPPO's gamma)")
      .Range(1e-6, 1.0);
}

ParamSpecs FinetuneSectionSpecs() {
  return {ParamSpec::String("policy", "models/base/policy.h5", "the policy to fine-tune (policy.h5 of a train run)"),
          ParamSpec::String("reward_model", "", "the learned reward (reward_model.h5 of fit-reward)"),
          LambdaSpec(),
          ParamSpec::Int("reward_member", -1,
                         "with an ensemble's file: fine-tune on this member alone (cost 1x) instead of the members' "
                         "mean (cost K x one model); -1 = the mean")
              .Min(-1),
          DeliverySpec(), DiscountSpec()};
}

FinetuneSummary RunFinetuneStage(const FinetuneOptions& options) {
  const std::string& where = options.source;
  if (!options.config.IsMap()) throw ConfigError(where + ": expected a mapping of key: value");
  YAML::Node config = YAML::Clone(options.config);
  if (!config["finetune"].IsDefined()) {
    throw ConfigError(where + ": missing the 'finetune' section (policy, reward_model, lambda)");
  }
  const Params section = Params::Resolve(FinetuneSectionSpecs(), config["finetune"], where + ": 'finetune'");
  FinetuneSummary summary;
  summary.policy = section.GetString("policy");
  summary.reward_model = section.GetString("reward_model");
  summary.lambda = section.GetDouble("lambda");
  for (const auto& [key, path] : {std::pair<std::string, std::string>{"policy", summary.policy},
                                  {"reward_model", summary.reward_model}}) {
    if (path.empty() || !std::filesystem::is_regular_file(path)) {
      throw ConfigError(where + ": 'finetune': " + key + " '" + path + "' is not a file");
    }
  }
  summary.reward_member = static_cast<int>(section.GetInt("reward_member"));
  const auto loaded = RewardModel::Load(summary.reward_model, GivenOrLoaded(options.registry));
  RewardModel* model = loaded.get();
  if (summary.reward_member >= 0) {
    auto* const ensemble = dynamic_cast<RewardEnsemble*>(loaded.get());
    if (!ensemble || summary.reward_member >= ensemble->Size()) {
      throw ConfigError(where + ": 'finetune': reward_member " + std::to_string(summary.reward_member) + " is not a member of " +
                        summary.reward_model + " (" +
                        (ensemble ? "an ensemble of " + std::to_string(ensemble->Size()) + ", members 0 to " +
                                        std::to_string(ensemble->Size() - 1)
                                  : std::string("one model, not an ensemble")) +
                        ")");
    }
    model = &ensemble->Member(summary.reward_member);
  }
  const RewardDelivery delivery =
      section.GetString("delivery") == "potential" ? RewardDelivery::kPotential : RewardDelivery::kTerminal;
  if (delivery == RewardDelivery::kPotential && !model->GivesRunningRewards()) {
    throw ConfigError(where + ": 'finetune': delivery potential needs running rewards (R of a trajectory so far), "
                      "which reward model '" + model->ComponentName() + "' of " + summary.reward_model +
                      " does not give; use delivery terminal");
  }
  LearnedRewardHook hook(*model, static_cast<float>(summary.lambda), delivery,
                         static_cast<float>(section.GetDouble("discount")));
  // Every default written out, so config.yaml records the section a resume must match.
  config["finetune"] = YAML::Clone(section.Yaml());

  TrainStageOptions train;
  train.config = config;
  train.source = where;
  train.run_dir = options.run_dir;
  train.resume = options.resume;
  train.communicator = options.communicator;
  train.registry = options.registry;
  train.sections = {"finetune"};
  train.reward_hook = &hook;
  train.inputs = {{"--reward-model", summary.reward_model}};
  train.init_policy = summary.policy;
  train.baseline_policy = summary.policy;
  train.baseline_label = "base";
  train.report_notes = "Fine-tuned from `" + summary.policy + "` with the learned reward `" + summary.reward_model +
                       "` (`" + model->ComponentName() + "`" + RewardDescription(*loaded, summary.reward_member) + ") at lambda " + section.Yaml()["lambda"].as<std::string>() +
                       ": each " + RecordedStyle(GivenOrLoaded(options.registry), model->Inputs().environment, "").learning_agent +
                       (delivery == RewardDelivery::kTerminal
                            ? std::string(" receives r + lambda (R - mean) / std at the end of its trajectory (mean ")
                            : " receives r + lambda (R - mean) / std as potential-based shaping on the running "
                              "prediction of R, discount " + section.Yaml()["discount"].as<std::string>() + " (mean ") +
                       fmt::format("{:.4g}, std {:.4g}", model->Scale().mean, model->Scale().std) + ").";
  summary.train = RunTrainStage(train);
  return summary;
}

}  // namespace prefmarl
