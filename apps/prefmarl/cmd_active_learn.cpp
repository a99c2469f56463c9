// `prefmarl active-learn --pool P.h5 --heldout H.h5 --evaluator NAME --teacher NAME --selector NAME
// --model NAME [--ensemble K] [--level agent|team] --initial N0 --batch B [--growth G] --budget N [--warm-start]
// [--seed S] [--set key=value ...] --out DIR [--resume]`: rounds of select -> label -> refit -> score
// (the framework's ActiveLearnStage) in a run folder.
#include <iostream>

#include "commands.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/stages/active_learn.hpp"
#include "prefmarl/stages/stage_commands.hpp"

namespace prefmarl::cli {
namespace {

struct ActiveLearnArgs {
  ActiveLearnOptions options;
  std::vector<std::string> overrides, teacher_overrides, selector_overrides;
  bool json = false;
};

void ActiveLearn(ActiveLearnArgs& args) {
  ActiveLearnOptions options = args.options;
  // The --set keys split as fit-reward splits them: training options and model parameters.
  FitRewardFlags flags;
  flags.model = options.model;
  flags.overrides = args.overrides;
  const FitRewardOptions split = FitRewardOptionsFrom(flags, LoadedRegistry());
  options.training = split.training;
  options.model_params = split.model_params;
  options.teacher_params = YAML::Node(YAML::NodeType::Map);
  ApplyOverrides(options.teacher_params, args.teacher_overrides);
  options.selector_params = YAML::Node(YAML::NodeType::Map);
  ApplyOverrides(options.selector_params, args.selector_overrides);
  const ActiveLearnSummary summary = ActiveLearnStage(options);
  if (args.json) {
    nlohmann::ordered_json j;
    j["finished"] = summary.finished;
    j["criterion"] = summary.criterion;
    j["model_path"] = summary.model_path;
    j["heldout_pairs"] = summary.heldout_pairs;
    j["rounds"] = nlohmann::ordered_json::array();
    for (const ActiveLearnRound& r : summary.rounds) j["rounds"].push_back(r.ToJson());
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << summary.BriefReport() << "\n";
  }
}

const CommandRegistration kActiveLearn("active-learn", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("active-learn",
                                 "Rounds of query selection, labelling by a simulated teacher and refitting a reward "
                                 "model, scored on a held-out set");
  auto args = std::make_shared<ActiveLearnArgs>();
  ActiveLearnOptions& o = args->options;
  cmd->add_option("--pool", o.pool_path, "Episodes the queries are drawn from (HDF5)")->required();
  cmd->add_option("--heldout", o.heldout_path,
                  "Episodes scored after every round (HDF5), every pair labelled by the evaluator; none may be in the pool")
      ->required();
  cmd->add_option("--evaluator", o.evaluator, "The criterion: the teacher's truth and the held-out labels")->required();
  cmd->add_option("--teacher", o.teacher, "Simulated teacher answering the queries: oracle, mistake, skip, equal, myopic, mix, stochastic")
      ->capture_default_str();
  cmd->add_option("--teacher-set", args->teacher_overrides, "key=value: a parameter of the teacher (mistake: p=0.1)")
      ->check(OverrideValidator());
  cmd->add_option("--selector", o.selector, "Query selector choosing each round's queries: uniform, disagreement, entropy, kcenter")
      ->capture_default_str();
  cmd->add_option("--selector-set", args->selector_overrides, "key=value: a parameter of the selector")
      ->check(OverrideValidator());
  cmd->add_option("--ensemble", o.ensemble, "Members of the reward-model ensemble each round fits (disagreement needs 2 or more)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--model", o.model, "Reward model: gnn_gru, team_level, lstm, ...")->required();
  cmd->add_option("--level", o.level,
                  "Feedback level: agent (a query is one episode) or team (a query is a pair of episodes); default: the "
                  "model's")
      ->check(CLI::IsMember({"agent", "team"}));
  cmd->add_option("--initial", o.initial, "Queries of round 0, drawn uniformly")->required();
  cmd->add_option("--batch", o.batch, "Queries per later round (the least, with --growth)")->required();
  cmd->add_option("--growth", o.growth,
                  "0: a fixed --batch; G > 1: each round asks max(B, (G - 1) x the queries so far)")
      ->capture_default_str();
  cmd->add_option("--budget", o.budget, "Queries in all")->required();
  cmd->add_flag("--warm-start", o.warm_start, "Refit from the previous round's weights instead of from scratch");
  cmd->add_option("--seed", o.seed, "Seed of selection, teacher, carve-out, batch order and weights (per round)")
      ->capture_default_str()
      ->check(SeedValidator());
  cmd->add_option("--set", args->overrides,
                  "key=value: a training option (as fit-reward's: max_epochs, patience, batch_episodes, ...) or a "
                  "model parameter")
      ->check(OverrideValidator());
  cmd->add_option("--out", o.out_dir, "Run folder to create")->required();
  cmd->add_flag("--resume", o.resume, "Continue the unfinished run of --out after its last finished round");
  // For tests of --resume: the run stops between rounds as a kill would stop it.
  cmd->add_option("--stop-after-rounds", o.stop_after_rounds)->group("");
  cmd->add_flag("--json", args->json, "Print a JSON summary");
  cmd->callback([args] { ActiveLearn(*args); });
});

}  // namespace
}  // namespace prefmarl::cli
