// RewardModel: a learned reward R(tau^i, tau^-i) for each learning agent of an episode, trained
// from preference pairs (feedback.hpp) with a Bradley-Terry loss.
//
// The split of work: a plugin supplies only the network that scores (episode, agent) and the
// features it reads; the framework owns everything around it, once, for every model: reading and
// encoding datasets, the Bradley-Terry training loop at either feedback level (team score = sum of
// its agents' scores), validation and early stopping, held-out accuracy (reward_training.hpp), the
// model file, and the online adapter that feeds fine-tuning (LearnedRewardHook).
//
// Use it offline (Encode each episode once, then Score batches on a tape) and online, beside an
// environment batch during fine-tuning: Begin(env) after every env.Reset(), Observe(env, actions)
// after every env.Step(actions), then TerminalRewards(). The online path costs O(1) per step in the
// episode length (a recurrent state per agent: why the paper takes a GRU over a Transformer) and
// gives the same reward as Score() on the recorded episode (tests/reward, 1e-5).
//
// The public entry points check their inputs and then call the protected Do* virtuals, so a
// plugin writes only the behaviour. Reward models in this repository: gnn_gru and team_level
// (plugins/gnn_gru), lstm, action_mix (the smallest).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/nn/modules.hpp"

namespace prefmarl {

// What a reward model reads of one episode, extracted once when a dataset is loaded so that
// training holds compact arrays instead of whole records.
struct EncodedEpisode {
  int64_t id = 0;        // EpisodeRecord::id
  int length = 0;        // steps
  int num_learning = 0;  // P
  // [length][P]: the action each learning agent took on each step, -1 where it did not act.
  std::vector<int8_t> action;
  // [P]: the last step (0-based) on which the agent acted, -1 if it never did. Its trajectory, and
  // the step on which it receives its learned reward online, end there.
  std::vector<int32_t> last_step;
  // The model's own per-episode features, in a layout of its choosing (EncodedWidth() floats per
  // state row of the episode when the model reads states, per step row when it reads steps).
  std::vector<float> features;

  bool Acted(int t, int agent) const { return action[static_cast<std::size_t>(t) * num_learning + agent] >= 0; }
};

// The environment a model was fitted for; online use refuses a batch of another shape.
struct RewardModelInputs {
  std::string environment;  // component name of the episodes' environment
  int num_learning = 0;
  int num_agents = 0;
  int obs_size = 0;
  int num_actions = 0;
  bool operator==(const RewardModelInputs&) const = default;
};

// Mean and standard deviation of the model's predicted rewards over the agents of its training
// split. Fine-tuning standardises R with them, so that lambda means the same for every model.
struct RewardScale {
  double mean = 0.0;
  double std = 1.0;
};

// The `feedback_level` parameter (agent or team) every reward model declares: the pairs it is
// trained on unless fit-reward's --level says otherwise.
ParamSpec FeedbackLevelSpec(const std::string& default_level);

class RewardModel : public Component {
 public:
  static constexpr const char* kInterfaceName = "reward_model";
  ~RewardModel() override;

  // ---- Setting up ----

  // Fixes the environment shape the model is built for and builds its network (sizes from the
  // parameters, input widths from `inputs`); initialises the weights from `seed`. Once per model.
  void Configure(const RewardModelInputs& inputs, uint64_t seed);
  bool Configured() const { return configured_; }
  const RewardModelInputs& Inputs() const { return inputs_; }
  // The feedback level it is trained at by default (its `feedback_level` parameter).
  FeedbackLevel DefaultLevel() const;

  // ---- Offline ----

  // Extracts what the model reads of `episode`. Throws FileError naming the episode when it does
  // not fit (another number of agents, no observations where the model needs them).
  EncodedEpisode Encode(const EpisodeRecord& episode) const;
  // Fits the input standardisation to the training episodes (once, before training).
  void FitInputStatistics(std::span<const EncodedEpisode* const> training);
  // Scores every learning agent of every episode of `batch`: a (B*P) x 1 node whose row
  // b*P + i is R(tau^i, tau^-i) of episode b. On a training tape gradients reach Network().
  // The episodes must stay alive and unchanged until the tape is reset.
  nn::Var Score(nn::Tape& tape, std::span<const EncodedEpisode* const> batch);
  // Training only: writes into `out` a transformed copy of `in`, drawn with `rng`, that the same
  // preferences hold for (the learning agents keep their indices and their verdicts): a symmetry
  // of the game that the model's inputs do not already ignore. False when the model declares
  // none, and `out` is then untouched; the trainer scores `in` itself.
  bool Augment(const EncodedEpisode& in, EncodedEpisode& out, Rng& rng) const;

  // The trainable parameters, and the fixed ones (input statistics) saved beside them.
  nn::Module& Network() { return DoNetwork(); }
  nn::Module& Statistics() { return DoStatistics(); }
  // The multiple of the training learning rate that `parameter` (one of Network()'s) learns at
  // when trained on pairs of `level`: 1 unless the model declares otherwise (parts of a network
  // that want a smaller or larger step, e.g. a recurrent cell's memory against feed-forward
  // layers, which may differ between the levels). Throws Error for a value that is not finite and
  // > 0, naming the model and the parameter.
  double LearningRateScale(const nn::Parameter& parameter, FeedbackLevel level) const;

  const RewardScale& Scale() const { return scale_; }
  void SetScale(const RewardScale& scale) { scale_ = scale; }

  // ---- Online, beside an environment batch ----

  // Throws ConfigError when `env` is another environment or has another shape than Inputs()
  // (naming both), so a caller can refuse it before starting any work.
  void CheckEnvironment(const Environment& env) const;
  // After every env.Reset() (every game starts a new episode). Checks the batch (CheckEnvironment).
  // With `running_rewards`, every Observe() also gives RunningRewards(); ConfigError when the model
  // cannot (GivesRunningRewards()).
  void Begin(const Environment& env, bool running_rewards = false);
  // After every env.Step(actions), with the actions that were applied; the environment's
  // StateRows()/FinalStateRows(), AgentDone() and EpisodeDone() are those of that step.
  void Observe(const Environment& env, std::span<const int32_t> actions);
  // [env][agent]: R of each agent whose trajectory ended on the last observed step (AgentDone),
  // raw (not standardised); 0 elsewhere. Its last acted step is where the reward belongs.
  std::span<const float> TerminalRewards() const { return terminal_rewards_; }
  // [env][agent], after Begin(env, true): R of the trajectory so far of each agent that acted on
  // the last observed step and goes on (raw; what TerminalRewards() would be had it ended there);
  // 0 elsewhere. Fine-tuning's potential-based delivery of R reads it (LearnedRewardHook).
  std::span<const float> RunningRewards() const { return running_rewards_; }
  // Whether the model gives RunningRewards(): a model that scores a trajectory step by step.
  bool GivesRunningRewards() const { return DoGivesRunningRewards(); }

  // ---- Files ----

  // Writes the model (identity, inputs, network, statistics, scale and the `attributes`, e.g. the
  // training dataset's name) to `path` through a temporary file; a RewardEnsemble writes each
  // member's network, statistics and scale (docs/formats.md, "Reward-model ensembles").
  void Save(const std::string& path, const std::vector<std::pair<std::string, std::string>>& attributes = {}) const;
  // Recreates a saved model through `registry` (a RewardEnsemble for an ensemble's file). FileError
  // names the file and what is wrong (for a damaged array, the array).
  static std::shared_ptr<RewardModel> Load(const std::string& path, const Registry& registry);
  // A saved model's string attribute ("" when absent).
  static std::string ReadAttribute(const std::string& path, const std::string& name);

 protected:
  // Builds the network for `inputs` and initialises it.
  virtual void DoConfigure(const RewardModelInputs& inputs, uint64_t seed) = 0;
  // Fills `out.features` (the rest of `out` is filled by Encode()).
  virtual void DoEncode(const EpisodeRecord& episode, EncodedEpisode& out) const = 0;
  virtual void DoFitInputStatistics(std::span<const EncodedEpisode* const> training) = 0;
  virtual nn::Var DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) = 0;
  // Writes `out.features` (as many floats as `in`'s) and returns true, or returns false without
  // touching `out`: the default, no symmetry. Augment() copies the rest of `in`.
  virtual bool DoAugment(const EncodedEpisode&, EncodedEpisode&, Rng&) const { return false; }
  virtual nn::Module& DoNetwork() = 0;
  virtual nn::Module& DoStatistics() = 0;
  virtual double DoLearningRateScale(const nn::Parameter&, FeedbackLevel) const { return 1.0; }
  // Online: start every game afresh / advance one step and write R into `terminal` ([env][agent],
  // zeroed by the caller) for the agents with AgentDone set, and, when `running` is not empty
  // (running rewards asked for; zeroed too), R so far into `running` for the agents that acted
  // and go on.
  virtual void DoBegin(const Environment& env) = 0;
  virtual void DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                         std::span<float> running) = 0;
  virtual bool DoGivesRunningRewards() const { return false; }
  // Whether the last Begin() asked for running rewards (set before DoBegin()).
  bool RunningRewardsAsked() const { return !running_rewards_.empty(); }
  // Whether Encode() needs the episode's observations.
  virtual bool ReadsObservations() const = 0;

 private:
  void RequireConfigured(const char* what) const;

  RewardModelInputs inputs_;
  bool configured_ = false;
  RewardScale scale_;
  std::vector<float> terminal_rewards_, running_rewards_;
};

}  // namespace prefmarl
