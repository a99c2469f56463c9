#include "prefmarl/stages/stage_commands.hpp"

#include <algorithm>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/params.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/reward/reward_model.hpp"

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
  if (flags.member) section["reward_member"] = *flags.member;
  options.source = flags.config;
  return options;
}

FitRewardOptions FitRewardOptionsFrom(const FitRewardFlags& flags, Registry& registry) {
  YAML::Node given(YAML::NodeType::Map);
  ApplyOverrides(given, flags.overrides);
  const ParamSpecs training_specs = RewardTrainingSpecs();
  const ParamSpecs& model_specs = registry.Find(RewardModel::kInterfaceName, flags.model).params;
  std::vector<std::string> training_keys, model_keys;
  for (const auto& spec : training_specs) training_keys.push_back(spec.name);
  for (const auto& spec : model_specs) model_keys.push_back(spec.name);
  YAML::Node training(YAML::NodeType::Map), model(YAML::NodeType::Map);
  for (const auto& item : given) {
    const std::string key = item.first.as<std::string>();
    const bool is_training = std::find(training_keys.begin(), training_keys.end(), key) != training_keys.end();
    if (!is_training && std::find(model_keys.begin(), model_keys.end(), key) == model_keys.end()) {
      // Both kinds of key, so that a typo of either finds its match.
      std::vector<std::string> valid = training_keys;
      valid.insert(valid.end(), model_keys.begin(), model_keys.end());
      auto join = [](const std::vector<std::string>& names) {
        std::string text;
        for (const auto& name : names) text += (text.empty() ? "" : ", ") + name;
        return names.empty() ? std::string("(none)") : text;
      };
      throw ConfigError("fit-reward: unknown --set key '" + key + "'" + UnknownKeyDetail(item.first, item.second, valid) +
                        "; valid keys: the training options " + join(training_keys) + "; the parameters of reward model '" +
                        flags.model + "' " + join(model_keys));
    }
    (is_training ? training : model)[key] = item.second;
  }
  FitRewardOptions options;
  options.registry = &registry;
  options.episodes_path = flags.episodes;
  options.labels_path = flags.labels;
  options.model = flags.model;
  options.model_params = model;
  options.level = flags.level;
  options.training = RewardTrainingOptionsFrom(Params::Resolve(training_specs, training, "--set"));
  options.training.noise = flags.noise;
  options.training.seed = flags.seed;
  if (flags.ensemble) {
    if (*flags.ensemble < 1) {
      throw ConfigError("fit-reward: --ensemble " + std::to_string(*flags.ensemble) +
                        " must be >= 1 (the number of reward models in the ensemble)");
    }
    options.training.ensemble = *flags.ensemble;
  }
  if (flags.bootstrap) options.training.bootstrap = true;
  options.distill_from = flags.distill_from;
  return options;
}

}  // namespace prefmarl
