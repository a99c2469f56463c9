#include "prefmarl/stage_commands.hpp"

#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/params.hpp"

namespace prefmarl {

TrainStageOptions TrainStageOptionsFrom(const TrainFlags& flags) {
  TrainStageOptions options;
  options.config = LoadYamlFile(flags.config);
  ApplyOverrides(options.config, flags.overrides);
  options.source = flags.config;
  return options;
}

FinetuneOptions FinetuneOptionsFrom(const FinetuneFlags& flags) {
  FinetuneOptions options;
  options.config = LoadYamlFile(flags.config);
  ApplyOverrides(options.config, flags.overrides);
  if (!options.config.IsMap()) throw ConfigError(flags.config + ": expected a mapping of key: value");
  YAML::Node section = options.config["finetune"];
  if (!flags.policy.empty()) section["policy"] = flags.policy;
  if (!flags.reward_model.empty()) section["reward_model"] = flags.reward_model;
  if (flags.lambda) section["lambda"] = *flags.lambda;
  options.source = flags.config;
  return options;
}

FitRewardOptions FitRewardOptionsFrom(const FitRewardFlags& flags) {
  YAML::Node given(YAML::NodeType::Map);
  ApplyOverrides(given, flags.overrides);
  const ParamSpecs training_specs = RewardTrainingSpecs();
  YAML::Node training(YAML::NodeType::Map), model(YAML::NodeType::Map);
  for (const auto& item : given) {
    const std::string key = item.first.as<std::string>();
    bool is_training = false;
    for (const auto& spec : training_specs) is_training = is_training || spec.name == key;
    (is_training ? training : model)[key] = item.second;
  }
  FitRewardOptions options;
  options.episodes_path = flags.episodes;
  options.labels_path = flags.labels;
  options.model = flags.model;
  options.model_params = model;
  options.level = flags.level;
  options.training = RewardTrainingOptionsFrom(Params::Resolve(training_specs, training, "--set"));
  options.training.noise = flags.noise;
  options.training.seed = flags.seed;
  return options;
}

}  // namespace prefmarl
