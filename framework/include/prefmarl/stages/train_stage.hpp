// The training stage: one experiment config in, one run folder out (see run.hpp). What
// `prefmarl train`, `prefmarl finetune`, `reproduce` and the benchmark apps run.
//
// Config keys (configs/base.yaml is the paper's base policy):
//   name: run folder name under runs_dir     runs_dir: where run folders go (default runs)
//   seed: the one seed of the run            total_env_steps, checkpoint_interval: env steps
//   keep_checkpoints: newest checkpoints kept (default 3, 0 = all)
//   environment: {name, params}              algorithm: {name, params}
//   evaluation: {episodes, seed, evaluators: [names]}  scored at the end, greedy and sampled
//   log_level: trace|debug|info|warn|error|off
// A caller may add sections of its own (TrainStageOptions::sections); they are saved in
// config.yaml with the rest, so a resume with other values is refused like any other change.
//
// The run folder: config.yaml (every default written out), inputs.yaml (the files the config and
// the options name, with their content fingerprints, which a resume checks), log.txt, metrics.csv,
// checkpoints/, policy.h5, evaluation.json, learning_curve.svg, report.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/evaluation.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl {

struct TrainStageOptions {
  // The experiment config (keys above), overrides already applied.
  YAML::Node config;
  // Names the config in messages (its file name).
  std::string source = "config";
  // The run folder; "" = <runs_dir>/<name> of the config.
  std::string run_dir;
  // Continue the run from its newest checkpoint (a run that has none starts).
  bool resume = false;
  // Top-level config sections that belong to the caller (e.g. finetune's `finetune`): saved in
  // config.yaml as given, not checked here.
  std::vector<std::string> sections;
  // Extra per-agent rewards during training (not owned; may be null).
  RewardHook* reward_hook = nullptr;
  // A policy file the algorithm starts from (TrainOptions::init_policy; "" = fresh).
  std::string init_policy;
  // A policy (registered name or .h5 file) scored on the same evaluation episodes as the trained
  // one and shown beside it in report.md ("" = none), e.g. the base policy of a fine-tuning run.
  std::string baseline_policy;
  std::string baseline_label = "baseline";
  // Files the run reads besides the config (source), init_policy and baseline_policy, with the
  // flags that name them (a fine-tuning run's reward model). None of these may lie in the run
  // folder (CheckOutputFolder): RunTrainStage refuses such a run before it makes anything.
  std::vector<NamedInput> inputs;
  // Markdown put under report.md's heading (e.g. what a fine-tuning run added to the reward).
  std::string report_notes;
  // The ranks training together, data-parallel (not owned; null = this process alone): each
  // steps its share of environment.params.num_envs games; rank 0 alone writes the run folder and
  // scores the policy (the other ranks return after training, with an empty evaluation).
  Communicator* communicator = nullptr;
  // Where the components come from (not owned; null = LoadedRegistry(), the built-in components
  // and every plugin found).
  Registry* registry = nullptr;

  // Empty when valid; otherwise the first problem, naming the field and its value.
  std::string Validate() const;
};

struct TrainStageSummary {
  std::string run_dir;
  std::string policy_path;
  int64_t env_steps = 0;
  int64_t trained_env_steps = 0;  // TrainSummary::trained_env_steps: the steps train_seconds covers
  double train_seconds = 0.0;
  std::vector<std::pair<std::string, double>> phase_seconds;  // TrainSummary::phase_seconds
  // The trained policy, greedy then sampled (empty when evaluation.episodes is 0).
  std::vector<PolicyEvaluation> evaluations;
  // The baseline policy on the same episodes, in the same order (empty without a baseline).
  std::vector<PolicyEvaluation> baseline_evaluations;
  // What evaluation.json holds (also printed by `train --json`).
  nlohmann::ordered_json ToJson() const;
  // "trained 2000000 env steps in 15 s (129000 env steps/s); success ... ".
  std::string BriefReport() const;
};

// Env steps per second of a run's evaluation.json: trained_env_steps over train_seconds, both of
// the invocation that finished the run (files written before trained_env_steps existed: env_steps,
// which overstates the rate of a resumed run).
double EnvStepsPerSecond(const nlohmann::ordered_json& evaluation);

// The scalar keys of a training config (name, runs_dir, seed, ...), for docs and checks.
ParamSpecs TrainConfigSpecs();
// The `evaluation` section's keys.
ParamSpecs TrainEvaluationSpecs();

// Trains, writes the run folder and scores the final policy. Throws ConfigError for a bad config
// (naming options.source and the key) before anything is written, and for a resume whose config
// differs from the folder's.
TrainStageSummary RunTrainStage(const TrainStageOptions& options);

}  // namespace prefmarl
