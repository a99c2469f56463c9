// `prefmarl rollout`: play N episodes of a policy and stream them into an episode file.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>

#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/checkpoint.hpp"
#include "prefmarl/collect.hpp"
#include "prefmarl/config.hpp"
#include "prefmarl/environment.hpp"
#include "prefmarl/episode_io.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/output_file.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/registry.hpp"

namespace prefmarl::cli {
namespace {

// The batch when neither a flag nor the environment config sets one.
constexpr EnvironmentBatch kDefaultBatch{16, 1};

struct RolloutOptions {
  std::string environment;  // empty: the only registered environment
  std::string env_config;
  std::vector<std::string> overrides;
  std::string policy;
  int64_t episodes = 0;
  uint64_t seed = 0;
  std::string out;
  std::optional<int> num_envs, threads;  // when not given: the environment config's, else the defaults below
  bool greedy = false;
  bool no_observations = false;
  bool json = false;
};

void Rollout(const RolloutOptions& o) {
  if (o.episodes < 1) throw ConfigError("--episodes must be >= 1, got " + std::to_string(o.episodes));
  if (o.num_envs && *o.num_envs < 1) throw ConfigError("--num-envs must be >= 1, got " + std::to_string(*o.num_envs));
  if (o.threads && *o.threads < 1) throw ConfigError("--threads must be >= 1, got " + std::to_string(*o.threads));
  CheckOutputFile(o.out, FileKind::kEpisodeDataset, {{"--policy", o.policy}, {"--env-config", o.env_config}});
  Registry& registry = LoadedRegistry();
  YAML::Node params = o.env_config.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(o.env_config);
  ApplyOverrides(params, o.overrides);
  // A flag wins over the config; the config over the defaults.
  EnvironmentBatch batch =
      EnvironmentBatch::FromYaml(params, kDefaultBatch, o.env_config.empty() ? "--set" : o.env_config + " / --set");
  if (o.num_envs) batch.num_envs = *o.num_envs;
  if (o.threads) batch.num_threads = *o.threads;
  // More games than episodes would only play episodes that are thrown away.
  batch.num_envs = static_cast<int>(std::min<int64_t>(batch.num_envs, o.episodes));
  const std::string name = o.environment.empty() ? DefaultEnvironment(registry, "--env") : o.environment;
  auto env = CreateEnvironment(registry, name, params, batch);
  auto policy = MakePolicy(o.policy, registry);

  EpisodeWriter writer(o.out, EpisodeFileHeader::ForEnvironment(*env, !o.no_observations));
  CollectOptions options;
  options.episodes = o.episodes;
  options.seed = o.seed;
  options.greedy = o.greedy;
  options.with_observations = !o.no_observations;
  // On a terminal the line is rewritten in place; in a log it is one line per report.
  const bool tty = isatty(fileno(stderr));
  options.progress = [tty](const CollectProgress& p) {
    const bool last = p.done == p.total;
    std::fprintf(stderr, "%srollout: %lld/%lld episodes, success %.1f%%, %.0f env-steps/s%s", tty ? "\r" : "",
                 static_cast<long long>(p.done), static_cast<long long>(p.total),
                 p.done ? 100.0 * p.successes / p.done : 0.0, p.seconds > 0 ? p.env_steps / p.seconds : 0.0,
                 tty && !last ? "" : "\n");
    std::fflush(stderr);
  };
  const CollectSummary summary =
      CollectEpisodes(*env, *policy, options, [&](EpisodeRecord&& record) { writer.Append(record); });
  writer.Close();
  if (o.json) {
    const double h = summary.SuccessCiHalfWidth();
    nlohmann::ordered_json out = {
        {"out", o.out},
        {"episodes", summary.episodes},
        {"seed", o.seed},
        {"policy", o.policy},
        {"actions", o.greedy ? "greedy" : "sampled"},
        {"success_rate", summary.SuccessRate()},
        {"success_ci95", {std::max(0.0, summary.SuccessRate() - h), std::min(1.0, summary.SuccessRate() + h)}},
        {"mean_length", static_cast<double>(summary.env_steps) / static_cast<double>(summary.episodes)},
        {"mean_return", summary.mean_return},
        {"seconds", summary.seconds}};
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("wrote %lld episodes to %s: success %.1f%% (%lld of %lld, 95%% CI +-%.1f), mean length %.1f steps\n",
              static_cast<long long>(summary.episodes), o.out.c_str(), 100.0 * summary.SuccessRate(),
              static_cast<long long>(summary.successes), static_cast<long long>(summary.episodes),
              100.0 * summary.SuccessCiHalfWidth(),
              static_cast<double>(summary.env_steps) / static_cast<double>(summary.episodes));
}

const CommandRegistration kRollout("rollout", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("rollout", "Play episodes of a policy and write them to an episode file (HDF5)");
  auto o = std::make_shared<RolloutOptions>();
  cmd->add_option("--policy", o->policy, "A registered policy (heuristic, random, ...) or a policy checkpoint file")->required();
  cmd->add_option("--episodes", o->episodes, "Number of episodes")->required();
  cmd->add_option("--seed", o->seed, "Seed; episode k is reset from DeriveSeed(seed, k)")
      ->required()
      ->transform(SeedValidator());
  cmd->add_option("--out", o->out, "Episode file to write (.h5)")->required();
  cmd->add_option("--env", o->environment, "Environment component (default: the only one registered)");
  cmd->add_option("--env-config", o->env_config, "YAML file of environment parameters");
  cmd->add_option("--set", o->overrides, "Environment parameter override key=value (repeatable)")
      ->check(OverrideValidator());
  cmd->add_option("--num-envs", o->num_envs,
                  "Games stepped together (default: the batch of --env-config / --set, else 16)");
  cmd->add_option("--threads", o->threads, "Threads stepping the games (default: the config's, else 1)");
  cmd->add_flag("--greedy", o->greedy, "Most likely actions instead of samples");
  cmd->add_flag("--json", o->json, "Print the summary as JSON");
  cmd->add_flag("--no-observations", o->no_observations, "Do not store the pursuers' observations");
  cmd->callback([o] { Rollout(*o); });
});

}  // namespace
}  // namespace prefmarl::cli
