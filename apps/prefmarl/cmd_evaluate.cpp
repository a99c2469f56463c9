// `prefmarl evaluate`: preference satisfaction under one or more criteria, with 95 % intervals and
// the share of episodes that give no agent-level pairs; either of the episodes of a dataset, or
// of a policy played on a fixed set of seeded episodes (with its success rate).
//   prefmarl evaluate --episodes FILE.h5 --evaluator NAME ... [--json]
//   prefmarl evaluate --policy FILE.h5|NAME --episodes 1000 --seed S [--evaluator NAME ...]
//                     [--sampled] [--env-set key=value ...] [--json]
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluation.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct EvaluateCommand {
  std::string episodes;
  std::string policy;
  uint64_t seed = 0;
  bool seed_given = false;
  bool sampled = false;
  std::string environment;  // empty: the only registered environment
  std::vector<std::string> env_overrides;
  std::vector<std::string> evaluators;
  std::vector<std::string> overrides;
  bool json = false;
};

nlohmann::ordered_json CriterionJson(const std::string& name, const Evaluator& evaluator,
                                     const SatisfactionStats& stats) {
  nlohmann::ordered_json result;
  result["evaluator"] = name;
  YAML::Emitter params;
  params << YAML::Flow << evaluator.ResolvedParams().Yaml();
  result["params"] = params.c_str();  // flow YAML, as `--set` and configs write them
  result.update(stats.ToJson());
  return result;
}

void EvaluateDataset(const EvaluateCommand& c, const std::vector<std::shared_ptr<Evaluator>>& evaluators) {
  if (evaluators.empty()) throw ConfigError("evaluate --episodes FILE.h5 needs at least one --evaluator");
  if (c.seed_given || c.sampled || !c.env_overrides.empty()) {
    throw ConfigError("--seed, --sampled and --env-set go with --policy; a dataset's episodes are already played");
  }
  const EpisodeReader reader(c.episodes);
  nlohmann::ordered_json out;
  out["episodes"] = c.episodes;
  out["results"] = nlohmann::ordered_json::array();
  const auto labels = LabelEpisodes(reader, evaluators);
  for (std::size_t k = 0; k < evaluators.size(); ++k) {
    const SatisfactionStats stats = SummarizeSatisfaction(labels[k]);
    if (c.json) {
      out["results"].push_back(CriterionJson(c.evaluators[k], *evaluators[k], stats));
    } else {
      std::printf("%s: %s\n", c.evaluators[k].c_str(), stats.BriefReport().c_str());
    }
  }
  if (c.json) std::cout << out.dump(2) << "\n";
}

void EvaluatePolicyCommand(const EvaluateCommand& c, const std::vector<std::shared_ptr<Evaluator>>& evaluators) {
  char* end = nullptr;
  const long long count = std::strtoll(c.episodes.c_str(), &end, 10);
  if (c.episodes.empty() || *end != '\0' || count < 1) {
    throw ConfigError("with --policy, --episodes is the number of episodes to play (>= 1), got '" + c.episodes + "'");
  }
  if (!c.seed_given) throw ConfigError("with --policy, --seed is required (the evaluation episodes are seeded)");
  Registry& registry = LoadedRegistry();
  YAML::Node env_params(YAML::NodeType::Map);
  ApplyOverrides(env_params, c.env_overrides);
  // Up to 250 games on both cores unless --env-set asks for another batch.
  const EnvironmentBatch batch = EnvironmentBatch::FromYaml(
      env_params, {static_cast<int>(std::min<long long>(250, count)), 2}, "--env-set");
  const std::string name = c.environment.empty() ? DefaultEnvironment(registry, "--env") : c.environment;
  auto env = CreateEnvironment(registry, name, env_params, batch);
  auto policy = MakePolicy(c.policy, registry);
  PolicyEvaluationOptions options;
  options.episodes = count;
  options.seed = c.seed;
  options.greedy = !c.sampled;
  options.evaluators = evaluators;
  const PolicyEvaluation result = EvaluatePolicy(*env, *policy, options);
  if (!c.json) {
    std::printf("%s\n", result.BriefReport().c_str());
    for (std::size_t k = 0; k < evaluators.size(); ++k) {
      std::printf("%s: %s\n", c.evaluators[k].c_str(), result.criteria[k].stats.BriefReport().c_str());
    }
    return;
  }
  nlohmann::ordered_json out = result.ToJson();
  out["policy"] = c.policy;
  out["criteria"] = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < evaluators.size(); ++k) {
    out["criteria"].push_back(CriterionJson(c.evaluators[k], *evaluators[k], result.criteria[k].stats));
  }
  std::cout << out.dump(2) << "\n";
}

void Evaluate(const EvaluateCommand& c) {
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  for (const auto& name : c.evaluators) evaluators.push_back(CreateEvaluator(LoadedRegistry(), name, c.overrides, c.evaluators));
  if (c.policy.empty()) {
    EvaluateDataset(c, evaluators);
  } else {
    EvaluatePolicyCommand(c, evaluators);
  }
}

const CommandRegistration kEvaluate("evaluate", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand(
      "evaluate", "Success rate of a policy and preference satisfaction of its (or a dataset's) episodes");
  auto c = std::make_shared<EvaluateCommand>();
  cmd->add_option("--episodes", c->episodes, "Episode file (.h5); with --policy, the number of episodes to play")
      ->required();
  cmd->add_option("--policy", c->policy, "A policy checkpoint (.h5) or registered policy to play");
  cmd->add_option("--seed", c->seed, "With --policy: episode k is reset from DeriveSeed(seed, k)")
      ->transform(SeedValidator())
      ->each([c](const std::string&) { c->seed_given = true; });
  cmd->add_flag("--sampled", c->sampled, "With --policy: sample actions (default: greedy, the most likely)");
  cmd->add_option("--env", c->environment, "With --policy: the environment component (default: the only one registered)");
  cmd->add_option("--env-set", c->env_overrides, "With --policy: environment parameter key=value (repeatable)")
      ->check(OverrideValidator());
  cmd->add_option("--evaluator", c->evaluators, "Evaluator (repeatable)");
  cmd->add_option("--set", c->overrides, "Evaluator parameter, e.g. crossing.crossing_window=12 (repeatable)")
      ->check(OverrideValidator());
  cmd->add_flag("--json", c->json, "Print JSON");
  cmd->callback([c] { Evaluate(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
