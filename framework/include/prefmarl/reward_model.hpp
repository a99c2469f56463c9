// RewardModel: a learned reward for each learning agent of an episode, trained from preferences.
//
// Offline it is fitted to episode records plus preference pairs (agent-level: two pursuers of one
// episode; team-level: two episodes, the team's reward being the sum of its agents' rewards) with
// a Bradley-Terry loss, and predicts each agent's reward for a whole episode. Online, during
// fine-tuning, it runs beside an environment batch: Begin() once, Observe() after every step,
// and TerminalRewards() for the agents whose episode ended on that step, so that the cost per
// step stays O(1) in the episode length (why the paper uses a GRU and not a Transformer).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/component.hpp"
#include "prefmarl/environment.hpp"
#include "prefmarl/episode.hpp"

namespace prefmarl {

enum class FeedbackLevel { kAgent, kTeam };
const char* ToString(FeedbackLevel level);  // "agent", "team"
FeedbackLevel FeedbackLevelFromString(const std::string& text);  // throws ConfigError

// One preference: (episode a, agent i) preferred over (episode b, agent j). Agent-level pairs
// have a == b; team-level pairs have i == j == -1 (the whole team).
struct PreferencePair {
  int32_t episode_a = 0, agent_a = -1;
  int32_t episode_b = 0, agent_b = -1;
};

struct RewardFitOptions {
  // Passes over the training pairs.
  int epochs = 20;
  // Pairs per gradient step.
  int batch_pairs = 64;
  uint64_t seed = 0;
};

struct RewardFitSummary {
  int epochs = 0;
  double final_loss = 0.0;
  double train_accuracy = 0.0;  // share of training pairs ordered correctly
  double seconds = 0.0;
};

class RewardModel : public Component {
 public:
  static constexpr const char* kInterfaceName = "reward_model";
  ~RewardModel() override;

  // Trains on `pairs` over `episodes` (indices in pairs refer to this vector).
  virtual RewardFitSummary Fit(const std::vector<EpisodeRecord>& episodes,
                               const std::vector<PreferencePair>& pairs,
                               const RewardFitOptions& options) = 0;
  // Predicted reward of every learning agent for the whole episode (size num_learning).
  virtual std::vector<float> Predict(const EpisodeRecord& episode) const = 0;

  // Online use beside a batch (see the header comment).
  virtual void Begin(const EnvironmentSpec& spec) = 0;
  // Called after each env.Step(actions) with the actions that were applied.
  virtual void Observe(const Environment& env, std::span<const int32_t> actions) = 0;
  // [env][agent]: the learned terminal reward of agents whose episode ended on the last step
  // (0 elsewhere).
  virtual std::span<const float> TerminalRewards() const = 0;

  // Parameters to and from an HDF5 checkpoint group (see docs/formats.md).
  virtual void Save(const std::string& path) const = 0;
  virtual void Load(const std::string& path) = 0;
};

}  // namespace prefmarl
