// The rollout stage: episodes of a policy played into an episode file (HDF5). What `prefmarl
// rollout` and reproduce's datasets run.
//
//   RolloutOptions options;
//   options.policy = "heuristic";  // a registered policy or a policy checkpoint file
//   options.episodes = 1000;
//   options.seed = 7;
//   options.out = "data/episodes.h5";
//   const RolloutSummary summary = RolloutStage(options);
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/output_file.hpp"

namespace prefmarl {

struct RolloutOptions {
  std::string environment;  // component name; "" = the only registered environment
  // Its parameters (a mapping; may be empty), the batch's num_envs and num_threads among them;
  // `env_source` names them in messages.
  YAML::Node env_params;
  std::string env_source = "--set";
  // The batch when env_params sets none; num_envs and threads, when given, win over both.
  EnvironmentBatch default_batch{16, 1};
  std::optional<int> num_envs, threads;
  std::string policy;  // a registered policy (heuristic, random, ...) or a policy checkpoint file
  int64_t episodes = 0;
  uint64_t seed = 0;  // episode k is reset from DeriveSeed(seed, k)
  bool greedy = false;
  bool with_observations = true;  // store the learning agents' observations (the reward models need them)
  // The episode file, written whole (EpisodeWriter); never one of `inputs`, nor a file of another kind.
  std::string out;
  std::vector<NamedInput> inputs;
  // Called about once a second and at the end; may be empty.
  std::function<void(const CollectProgress&)> progress;
  // Where the environment and the policy come from (not owned; null = LoadedRegistry(), the built-in components
  // and every plugin found).
  Registry* registry = nullptr;

  // False with a message naming the field (by its flag of `prefmarl rollout`), its value and the
  // constraint.
  bool IsValid(std::string* error) const;
};

struct RolloutSummary {
  CollectSummary collect;
  std::string out;
  std::string policy;
  uint64_t seed = 0;
  bool greedy = false;
  double MeanLength() const;
  // "wrote N episodes to OUT: success ...% (S of N, 95% CI +-H), mean length L steps"
  std::string BriefReport() const;
  // {out, episodes, seed, policy, actions, success_rate, success_ci95, mean_length, mean_return, seconds}
  nlohmann::ordered_json ToJson() const;
};

// Checks the options and the output (CheckOutputFile) before it reads anything, creates the
// environment and the policy, and plays the episodes into `out` (CollectToFile).
RolloutSummary RolloutStage(const RolloutOptions& options);

// Plays the episodes of `options` on `env` into the episode file `out` (its header from `env` and
// options.with_observations); leaves env reset and without a recorder.
CollectSummary CollectToFile(Environment& env, Policy& policy, const CollectOptions& options, const std::string& out);

}  // namespace prefmarl
