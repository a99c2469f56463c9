// Algorithm: trains or fine-tunes a policy on an environment batch.
//
// An optional RewardHook adds per-agent rewards after each step (fine-tuning plugs the learned
// reward x lambda in here). Training writes checkpoints into a run folder and can resume from the
// last one with the same results as an uninterrupted run.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/component.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/policy.hpp"

namespace prefmarl {

// Extra reward, added to the environment's rewards before the algorithm uses them.
//
// Contract: the algorithm calls OnReset(env) after every env.Reset() it makes (at the start and
// wherever it restarts the whole batch, e.g. at checkpoint boundaries), and AddRewards() after
// every env.Step(). A reward added for agent k on a step where env.AgentDone()[k] is set belongs to
// k's last transition: the step k last acted on (IPPO's last valid sample of k's trajectory, see
// gae.hpp), also when k died before its episode ended. A learned terminal reward must be added
// there, not at the episode's end, where a dead agent has no sample and it would be dropped.
class RewardHook {
 public:
  virtual ~RewardHook();
  // Throws ConfigError when the hook cannot serve `env` (e.g. a learned reward made for another
  // environment), so a training stage refuses it before it writes anything. Default: any.
  virtual void CheckEnvironment(const Environment& env) const;
  // Every game of `env` has just started a new episode.
  virtual void OnReset(const Environment& env) = 0;
  // After env.Step(actions): add to `rewards` ([env][agent], initially env.Rewards()).
  virtual void AddRewards(const Environment& env, std::span<const int32_t> actions,
                          std::span<float> rewards) = 0;
};

struct TrainOptions {
  // Environment steps (one step of one game) to train for, in total across resumes.
  int64_t total_env_steps = 0;
  // Run folder for metrics.csv and checkpoints ("" = none).
  std::string run_dir;
  // Environment steps between checkpoints (0 = only the final one).
  int64_t checkpoint_interval = 0;
  // Checkpoints kept in run_dir: the newest `keep_checkpoints` (the final one among them);
  // older ones are removed as new ones are written. 0 keeps every checkpoint.
  int64_t keep_checkpoints = 3;
  // Continue from the newest checkpoint of run_dir that reads.
  bool resume = false;
  uint64_t seed = 0;
  RewardHook* reward_hook = nullptr;  // not owned; may be null
  // A policy file (.h5, as `train` writes) whose weights the algorithm starts from, e.g. the base
  // policy of a fine-tuning run ("" = the algorithm's own initialisation). A resumed run
  // continues from its checkpoint instead.
  std::string init_policy;
  // The ranks training together, data-parallel (not owned; null = this process alone). Every rank
  // calls Train() with the same options on its own share of the games (an environment of its own);
  // the algorithm keeps their parameters identical. Rank 0 alone writes run_dir; every rank reads
  // it to resume, so it must be one folder all ranks see (a shared file system across nodes).
  Communicator* communicator = nullptr;
  // Iterations between checks that every rank holds the same parameters (a checksum compared
  // across ranks; a mismatch stops the run with an Error). Unused alone.
  int64_t rank_check_interval = 1;
};

struct TrainSummary {
  int64_t env_steps = 0;          // at the end (a resumed run counts the steps before its resume too)
  int64_t trained_env_steps = 0;  // trained by this invocation: env_steps less those a resume started from
  double seconds = 0.0;           // this invocation's
  double final_success_rate = 0.0;
  // Where this invocation's time went, by phase in the algorithm's own words (IPPO: stepping,
  // inference, reward_hook, update, and allreduce with several ranks), for reports; may be empty.
  std::vector<std::pair<std::string, double>> phase_seconds;
};

class Algorithm : public Component {
 public:
  static constexpr const char* kInterfaceName = "algorithm";
  ~Algorithm() override;

  virtual TrainSummary Train(Environment& env, const TrainOptions& options) = 0;
  // The current policy (shares parameters with the algorithm).
  virtual std::shared_ptr<Policy> CurrentPolicy() = 0;
  virtual void SaveCheckpoint(const std::string& path) const = 0;
  virtual void LoadCheckpoint(const std::string& path) = 0;
};

}  // namespace prefmarl
