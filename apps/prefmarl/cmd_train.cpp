// `prefmarl train --config FILE.yaml [--set key=value ...] [--resume]`: trains a policy with an
// Algorithm component on an Environment component and writes runs/<name>/ (see run.hpp).
//
// Config keys (configs/base.yaml is the paper's base policy):
//   name: run folder name under runs_dir     runs_dir: where run folders go (default runs)
//   seed: the one seed of the run            total_env_steps, checkpoint_interval: env steps
//   keep_checkpoints: newest checkpoints kept (default 3, 0 = all)
//   environment: {name, params}              algorithm: {name, params}
//   evaluation: {episodes, seed, evaluators: [names]}  scored at the end, greedy and sampled
//   log_level: trace|debug|info|warn|error
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/algorithm.hpp"
#include "prefmarl/checkpoint.hpp"
#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/evaluation.hpp"
#include "prefmarl/plot.hpp"
#include "prefmarl/logging.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/run.hpp"

namespace prefmarl::cli {
namespace {

struct TrainArgs {
  std::string config_path;
  std::vector<std::string> overrides;
  bool resume = false;
  bool json = false;
};

// learning_curve.svg: the success rate of the training episodes against env steps, from
// metrics.csv (an algorithm whose metrics lack those columns gets no curve).
void WriteLearningCurve(const RunDirectory& run) {
  ChartOptions chart;
  chart.title = "Learning curve (success rate of the training episodes, sampled actions)";
  chart.x_label = "environment steps";
  chart.y_label = "success rate";
  chart.y_min = 0.0;
  chart.y_max = 1.0;
  try {
    WriteFileAtomically(run.File("learning_curve.svg"),
                        CsvLinePlotSvg(run.File("metrics.csv"), "env_steps", {"success_rate"}, chart));
  } catch (const FileError& e) {
    Log().warn("no learning curve: {}", e.what());
  }
}

// The scalar keys of a training config.
ParamSpecs TrainConfigSpecs() {
  return {ParamSpec::String("name", "", "run folder name under runs_dir"),
          ParamSpec::String("runs_dir", "runs", "folder of the run folders"),
          ParamSpec::Int("seed", 0, "the one seed of the run").NonNegative(),
          ParamSpec::Int("total_env_steps", 0, "environment steps to train for (one step of one game)")
              .Positive()
              .Max(1e15),
          ParamSpec::Int("checkpoint_interval", 0, "env steps between checkpoints (0 = only at the end)")
              .NonNegative()
              .Max(1e15),
          ParamSpec::Int("keep_checkpoints", 3, "newest checkpoints kept, the final one among them (0 = all)")
              .NonNegative(),
          ParamSpec::String("log_level", "info", "log level of the run")
              .Choices({"trace", "debug", "info", "warn", "error", "off"})};
}

// The `evaluation` section: the final policy is scored on these episodes, greedy and sampled.
ParamSpecs EvaluationSpecs() {
  return {ParamSpec::Int("episodes", 1000, "evaluation episodes (0 = none)").NonNegative(),
          ParamSpec::Int("seed", 20260000, "seed of the evaluation episodes").NonNegative(),
          ParamSpec::StringList("evaluators", {}, "criteria to score (evaluator names)")};
}

void Train(const TrainArgs& args) {
  YAML::Node config = LoadYamlFile(args.config_path);
  ApplyOverrides(config, args.overrides);
  const std::string where = args.config_path;
  if (!config.IsMap()) throw ConfigError(where + ": expected a mapping of key: value");
  // The scalar keys are declared parameters, so they get the same checks and messages as a
  // component's; the component sections are checked by their components.
  YAML::Node scalars(YAML::NodeType::Map);
  for (const auto& item : config) {
    const std::string key = item.first.as<std::string>();
    if (key != "environment" && key != "algorithm" && key != "evaluation") scalars[key] = item.second;
  }
  for (const char* key : {"name", "seed", "total_env_steps"}) {
    if (!scalars[key].IsDefined()) throw ConfigError(where + ": missing '" + std::string(key) + "'");
  }
  const Params run_params = Params::Resolve(TrainConfigSpecs(), scalars, where);
  const YAML::Node evaluation_given =
      config["evaluation"].IsDefined() ? config["evaluation"] : YAML::Node(YAML::NodeType::Map);
  const Params evaluation = Params::Resolve(EvaluationSpecs(), evaluation_given, where + ": 'evaluation'");
  SetLogLevel(run_params.GetString("log_level"));
  const std::string name = run_params.GetString("name");
  // One folder name, so that the run lands in runs_dir and nowhere else.
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    throw ConfigError(where + ": 'name' is '" + name + "'; a run name is one folder name (not empty, no '/', not '.' or '..')");
  }
  const std::string runs_dir = run_params.GetString("runs_dir");
  const uint64_t seed = static_cast<uint64_t>(run_params.GetInt("seed"));
  const int64_t total = run_params.GetInt("total_env_steps");
  const int64_t interval = run_params.GetInt("checkpoint_interval");
  const int64_t eval_episodes = evaluation.GetInt("episodes");
  const uint64_t eval_seed = static_cast<uint64_t>(evaluation.GetInt("seed"));
  const std::vector<std::string> evaluator_names = evaluation.GetStrings("evaluators");

  Registry& registry = LoadedRegistry();
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  for (const auto& name : evaluator_names) evaluators.push_back(registry.Create<Evaluator>(name));
  const ComponentChoice env_choice = ReadComponentChoice(config, "environment", where);
  const ComponentChoice algo_choice = ReadComponentChoice(config, "algorithm", where);
  auto env = registry.Create<Environment>(env_choice.name, env_choice.params);
  auto algorithm = registry.Create<Algorithm>(algo_choice.name, algo_choice.params);

  // Save the resolved config: every default written out, so the folder alone repeats the run.
  YAML::Node resolved = YAML::Clone(run_params.Yaml());
  resolved["evaluation"] = YAML::Clone(evaluation.Yaml());
  resolved["environment"] = YAML::Node(YAML::NodeType::Map);
  resolved["environment"]["name"] = env_choice.name;
  resolved["environment"]["params"] = YAML::Clone(env->ResolvedParams().Yaml());
  resolved["algorithm"] = YAML::Node(YAML::NodeType::Map);
  resolved["algorithm"]["name"] = algo_choice.name;
  resolved["algorithm"]["params"] = YAML::Clone(algorithm->ResolvedParams().Yaml());
  const RunDirectory run = RunDirectory::Open(runs_dir + "/" + name, resolved, args.resume);
  Log().info("run {}: {} on {} for {} env steps (seed {})", run.Root(), algo_choice.name, env_choice.name, total, seed);

  TrainOptions options;
  options.total_env_steps = total;
  options.run_dir = run.Root();
  options.checkpoint_interval = interval;
  options.keep_checkpoints = run_params.GetInt("keep_checkpoints");
  options.resume = args.resume && run.Started();
  options.seed = seed;
  const TrainSummary summary = algorithm->Train(*env, options);

  const std::string policy_path = run.File("policy.h5");
  {
    auto file = h5::File::Create(policy_path);
    auto group = file.Root().CreateGroup("policy");
    auto policy = algorithm->CurrentPolicy();
    WriteComponentIdentity(group, *policy);
    policy->SaveState(group);
    file.Commit();
  }
  Log().info("done: {} env steps in {:.1f} s; final policy {}", summary.env_steps, summary.seconds, policy_path);

  // Score the final policy on a fixed evaluation set, greedy (the reported figure) and sampled.
  nlohmann::ordered_json out = {{"run", run.Root()},           {"env_steps", summary.env_steps},
                                {"train_seconds", summary.seconds}, {"policy", policy_path},
                                {"evaluations", nlohmann::ordered_json::array()}};
  std::string report = "# Run " + name + "\n\nTrained " + std::to_string(summary.env_steps) + " env steps in " +
                       std::to_string(static_cast<int>(summary.seconds)) + " s (" +
                       std::to_string(static_cast<int>(summary.env_steps / std::max(summary.seconds, 1e-9))) +
                       " env steps/s) with `" + algo_choice.name + "` on `" + env_choice.name + "`, seed " +
                       std::to_string(seed) + ". Config: `config.yaml`; curve: `learning_curve.svg`.\n\n";
  if (eval_episodes > 0) {
    for (bool greedy : {true, false}) {
      PolicyEvaluationOptions options;
      options.episodes = eval_episodes;
      options.seed = eval_seed;
      options.greedy = greedy;
      options.evaluators = evaluators;
      const PolicyEvaluation evaluation = EvaluatePolicy(*env, *algorithm->CurrentPolicy(), options);
      Log().info("evaluation: {}", evaluation.BriefReport());
      report += "- " + evaluation.BriefReport() + "\n";
      out["evaluations"].push_back(evaluation.ToJson());
    }
  }
  WriteFileAtomically(run.File("evaluation.json"), out.dump(2) + "\n");
  WriteLearningCurve(run);
  WriteFileAtomically(run.File("report.md"), report);
  if (args.json) std::cout << out.dump(2) << "\n";
}

const CommandRegistration kTrain("train", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("train", "Train a policy (writes runs/<name>/: config, log, metrics.csv, checkpoints)");
  auto args = std::make_shared<TrainArgs>();
  cmd->add_option("--config", args->config_path, "Experiment YAML, e.g. configs/base.yaml")->required();
  cmd->add_option("--set", args->overrides, "key=value override of the config (repeatable), e.g. seed=2");
  cmd->add_flag("--resume", args->resume, "Continue the run from its last checkpoint");
  cmd->add_flag("--json", args->json, "Print a JSON summary at the end");
  cmd->callback([args] { Train(*args); });
});

}  // namespace
}  // namespace prefmarl::cli
