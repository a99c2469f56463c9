#include "prefmarl/stages/rollout.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/registry.hpp"

namespace prefmarl {

bool RolloutOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& text) {
    if (error) *error = text;
    return false;
  };
  if (episodes < 1) return fail("--episodes must be >= 1, got " + std::to_string(episodes));
  if (num_envs && *num_envs < 1) return fail("--num-envs must be >= 1, got " + std::to_string(*num_envs));
  if (threads && *threads < 1) return fail("--threads must be >= 1, got " + std::to_string(*threads));
  return true;
}

double RolloutSummary::MeanLength() const {
  return static_cast<double>(collect.env_steps) / static_cast<double>(collect.episodes);
}

std::string RolloutSummary::BriefReport() const {
  return fmt::format("wrote {} episodes to {}: success {:.1f}% ({} of {}, 95% CI +-{:.1f}), mean length {:.1f} steps",
                     collect.episodes, out, 100.0 * collect.SuccessRate(), collect.successes, collect.episodes,
                     100.0 * collect.SuccessCiHalfWidth(), MeanLength());
}

nlohmann::ordered_json RolloutSummary::ToJson() const {
  const double rate = collect.SuccessRate(), h = collect.SuccessCiHalfWidth();
  return {{"out", out},
          {"episodes", collect.episodes},
          {"seed", seed},
          {"policy", policy},
          {"actions", greedy ? "greedy" : "sampled"},
          {"success_rate", rate},
          {"success_ci95", {std::max(0.0, rate - h), std::min(1.0, rate + h)}},
          {"mean_length", MeanLength()},
          {"mean_return", collect.mean_return},
          {"seconds", collect.seconds}};
}

CollectSummary CollectToFile(Environment& env, Policy& policy, const CollectOptions& options, const std::string& out) {
  EpisodeWriter writer(out, EpisodeFileHeader::ForEnvironment(env, options.with_observations));
  const CollectSummary summary =
      CollectEpisodes(env, policy, options, [&](EpisodeRecord&& record) { writer.Append(record); });
  writer.Close();
  return summary;
}

RolloutSummary RolloutStage(const RolloutOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw ConfigError(error);
  CheckOutputFile(o.out, FileKind::kEpisodeDataset, o.inputs);
  Registry& registry = GivenOrLoaded(o.registry);
  const YAML::Node params = o.env_params ? o.env_params : YAML::Node(YAML::NodeType::Map);
  // A flag wins over the config; the config over the defaults.
  EnvironmentBatch batch = EnvironmentBatch::FromYaml(params, o.default_batch, o.env_source);
  if (o.num_envs) batch.num_envs = *o.num_envs;
  if (o.threads) batch.num_threads = *o.threads;
  // More games than episodes would only play episodes that are thrown away.
  batch.num_envs = static_cast<int>(std::min<int64_t>(batch.num_envs, o.episodes));
  const std::string name = o.environment.empty() ? DefaultEnvironment(registry, "--env") : o.environment;
  auto env = CreateEnvironment(registry, name, params, batch);
  auto policy = MakePolicy(o.policy, registry);

  CollectOptions options;
  options.episodes = o.episodes;
  options.seed = o.seed;
  options.greedy = o.greedy;
  options.with_observations = o.with_observations;
  options.progress = o.progress;
  RolloutSummary summary;
  summary.collect = CollectToFile(*env, *policy, options, o.out);
  summary.out = o.out;
  summary.policy = o.policy;
  summary.seed = o.seed;
  summary.greedy = o.greedy;
  return summary;
}

}  // namespace prefmarl
