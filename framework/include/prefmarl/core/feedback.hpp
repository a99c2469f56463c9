// From label records to feedback: the agent-level and team-level preference pairs, label noise,
// the fixed 80/20 split by episode, and preference satisfaction (docs/reward_models.md,
// docs/evaluators.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>

#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl {

// ---- Feedback levels ----

enum class FeedbackLevel { kAgent, kTeam };
const char* ToString(FeedbackLevel level);                        // "agent", "team"
FeedbackLevel FeedbackLevelFromString(const std::string& text);  // throws ConfigError

// One preference, the only pair type of the pipeline, keyed by episode id (LabelRecord::episode,
// EpisodeRecord::id), never by a position in some vector.
// - Agent level: learning agent `better_agent` over `worse_agent` of one episode
//   (better_episode == worse_episode).
// - Team level: the team of episode `better_episode` over the team of `worse_episode`; the agents
//   are -1, and a team's reward is the sum of its learning agents' rewards.
struct PreferencePair {
  FeedbackLevel level = FeedbackLevel::kAgent;
  int64_t better_episode = 0;
  int64_t worse_episode = 0;
  int32_t better_agent = -1;
  int32_t worse_agent = -1;

  static PreferencePair Agents(int64_t episode, int32_t better, int32_t worse) {
    return {FeedbackLevel::kAgent, episode, episode, better, worse};
  }
  static PreferencePair Teams(int64_t better, int64_t worse) { return {FeedbackLevel::kTeam, better, worse, -1, -1}; }
  bool operator==(const PreferencePair&) const = default;
};

// Every (good, poor) pair of every record, in record order, then better, then worse. An episode
// whose learning agents are all good or all poor gives none.
std::vector<PreferencePair> AgentLevelPairs(std::span<const LabelRecord> records);

// The agent-level pairs across episodes that the within-episode pairs `within` imply: a verdict is
// absolute, so every better (good) agent of them ranks above every worse (poor) agent of another
// episode. Each agent counts once however many pairs name it; ordered by the good agent's first
// appearance, then the poor agent's. Agent-level pairs only.
std::vector<PreferencePair> CrossEpisodePairs(std::span<const PreferencePair> within);

// `count` distinct team-level pairs of distinct episodes of `records` (one pool), drawn uniformly
// among the pairs with unequal team shares (ties give no pair; the episode with the higher share
// of good agents is better), reproducible from `seed`. Pass the number of agent-level pairs so
// that both feedback levels see the same amount of feedback. Throws ConfigError when the pool has
// fewer than `count` untied pairs (saying how many it has).
std::vector<PreferencePair> TeamLevelPairs(std::span<const LabelRecord> records, std::size_t count, uint64_t seed);

// ---- The split by episode ----

inline constexpr double kTrainFraction = 0.8;
// Fixed so that every experiment of a dataset scores models on the same held-out episodes.
inline constexpr uint64_t kSplitSeed = 0x5eed5717ULL;

struct EpisodeSplit {
  std::vector<int64_t> train;  // ascending
  std::vector<int64_t> eval;   // ascending
  std::unordered_set<int64_t> train_set;
  bool IsTrain(int64_t episode) const { return train_set.count(episode) != 0; }
};

// Shuffles the distinct episode ids with Rng(seed) and puts round(train_fraction * N) of them in
// the training split, the rest in the evaluation split. Depends only on the set of ids (not on
// their order) and the seed. train_fraction must lie in [0, 1] (ConfigError otherwise).
EpisodeSplit SplitByEpisode(std::span<const int64_t> episode_ids, double train_fraction = kTrainFraction,
                            uint64_t seed = kSplitSeed);

// The split for pairs given as they are (a person's team-level records, TeamLabelRecord): the
// episodes of `episode_ids` joined by a pair of `pairs` stay on one side, so no pair spans the
// two parts and no episode of one part is compared with the other's. The groups of episodes so
// joined (an episode in no pair is a group of its own) are split as SplitByEpisode splits ids,
// each group by its smallest id, so round(train_fraction * groups) groups go to training.
EpisodeSplit SplitByEpisodeGroup(std::span<const PreferencePair> pairs, std::span<const int64_t> episode_ids,
                                 double train_fraction = kTrainFraction, uint64_t seed = kSplitSeed);

// ---- Label noise ----

// round(p * n): the exact number of labels a noise level p flips among n.
std::size_t NoiseFlipCount(double p, std::size_t n);

// Flips (good <-> poor) exactly NoiseFlipCount(p, N) of the N agent labels of the records whose
// episode is in split.train, chosen uniformly without replacement with Rng(seed); a flipped agent
// gets an Evidence of kind "noise_flip". Records of evaluation episodes are never touched.
// p in [0, 1] (ConfigError otherwise). Returns the number flipped.
std::size_t FlipAgentLabels(std::vector<LabelRecord>& records, const EpisodeSplit& split, double p, uint64_t seed);

// Team-level noise: swaps better and worse in exactly NoiseFlipCount(p, N) of the N pairs, chosen
// the same way. Pass the training split's pairs only. Returns the number flipped.
std::size_t FlipTeamPairs(std::vector<PreferencePair>& pairs, double p, uint64_t seed);

// ---- Preference satisfaction ----

// Mean over the records (episodes) of the share of learning agents labelled good; 0 for no records.
double PreferenceSatisfaction(std::span<const LabelRecord> records);

// Satisfaction of a policy under one criterion, with a 95 % interval over episodes.
struct SatisfactionStats {
  std::size_t episodes = 0;
  std::size_t agents = 0;
  std::size_t good_agents = 0;
  double satisfaction = 0.0;  // mean over episodes of the team share
  // Normal-approximation 95 % interval of that mean (mean +- 1.96 s / sqrt(n), s the sample
  // standard deviation of the episode shares), clipped to [0, 1]; NaN with fewer than 2 episodes.
  double ci_low = 0.0;
  double ci_high = 0.0;
  std::size_t agent_pairs = 0;          // agent-level pairs the records give
  std::size_t no_pair_episodes = 0;     // episodes whose agents are all good or all poor
  double NoPairShare() const { return episodes ? static_cast<double>(no_pair_episodes) / episodes : 0.0; }
  // The interval in percent, "[59.8, 62.6]", or "(no interval from 1 episode)" when it is undefined.
  std::string IntervalText() const;
  // "satisfaction 61.2 % [59.8, 62.6] over 1000 episodes (5000 agents); 4180 agent pairs; 18.0 %
  // of episodes give no pairs"
  std::string BriefReport() const;
  // {episodes, agents, good_agents, satisfaction, ci95: [low, high] (null when undefined),
  //  agent_pairs, no_pair_share}
  nlohmann::ordered_json ToJson() const;
};

SatisfactionStats SummarizeSatisfaction(std::span<const LabelRecord> records);

}  // namespace prefmarl
