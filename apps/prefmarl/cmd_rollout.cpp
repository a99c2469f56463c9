// `prefmarl rollout`: play N episodes of a policy and stream them into an episode file (the
// framework's RolloutStage).
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/stages/rollout.hpp"

namespace prefmarl::cli {
namespace {

struct RolloutArgs {
  RolloutOptions options;
  std::string env_config;
  std::vector<std::string> overrides;
  bool no_observations = false;
  bool json = false;
};

void Rollout(const RolloutArgs& args) {
  RolloutOptions options = args.options;
  options.env_params = args.env_config.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(args.env_config);
  ApplyOverrides(options.env_params, args.overrides);
  options.env_source = args.env_config.empty() ? "--set" : args.env_config + " / --set";
  options.with_observations = !args.no_observations;
  options.inputs = {{"--policy", options.policy}, {"--env-config", args.env_config}};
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
  const RolloutSummary summary = RolloutStage(options);
  std::cout << (args.json ? summary.ToJson().dump(2) : summary.BriefReport()) << "\n";
}

const CommandRegistration kRollout("rollout", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("rollout", "Play episodes of a policy and write them to an episode file (HDF5)");
  auto o = std::make_shared<RolloutArgs>();
  cmd->add_option("--policy", o->options.policy, "A registered policy (heuristic, random, ...) or a policy checkpoint file")->required();
  cmd->add_option("--episodes", o->options.episodes, "Number of episodes")->required();
  cmd->add_option("--seed", o->options.seed, "Seed; episode k is reset from DeriveSeed(seed, k)")
      ->required()
      ->transform(SeedValidator());
  cmd->add_option("--out", o->options.out, "Episode file to write (.h5)")->required();
  cmd->add_option("--env", o->options.environment, "Environment component (default: the only one registered)");
  cmd->add_option("--env-config", o->env_config, "YAML file of environment parameters");
  cmd->add_option("--set", o->overrides, "Environment parameter override key=value (repeatable)")
      ->check(OverrideValidator());
  cmd->add_option("--num-envs", o->options.num_envs,
                  "Games stepped together (default: the batch of --env-config / --set, else 16)");
  cmd->add_option("--threads", o->options.threads, "Threads stepping the games (default: the config's, else 1)");
  cmd->add_flag("--greedy", o->options.greedy, "Most likely actions instead of samples");
  cmd->add_flag("--json", o->json, "Print the summary as JSON");
  cmd->add_flag("--no-observations", o->no_observations, "Do not store the pursuers' observations");
  cmd->callback([o] { Rollout(*o); });
});

}  // namespace
}  // namespace prefmarl::cli
