// QuerySelector: picks which queries a person (or a simulated teacher) answers next, from a pool of
// episodes and the per-agent rewards that the members of a reward-model ensemble predict for them
// (docs/feedback_efficiency.md, "Query selection").
//
// A query is what a person is shown once: at agent level one episode (every learning agent judged), at
// team level one pair of episodes. The input is plain arrays, so a selector needs no reward model:
// the caller scores the pool with each member and passes the rewards.
//
// The public Select() checks its input and what the plugin returns, then calls the protected
// DoSelect(), so a plugin writes only the choice. Selectors in this repository: uniform,
// disagreement, entropy, pair_error and kcenter (plugins/query_selectors).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl {

// Episode ids (SelectionInput::episodes' values, EpisodeRecord::id), never positions.
struct Query {
  int64_t episode = 0;
  int64_t other = -1;  // agent level: -1; team level: the second episode of the pair
  bool operator==(const Query&) const = default;
};

struct SelectionInput {
  FeedbackLevel level = FeedbackLevel::kAgent;
  int members = 1;  // K >= 1 ensemble members
  int agents = 0;   // P >= 1 learning agents per episode
  // Distinct ids of every episode of the pool, labelled or not.
  std::vector<int64_t> episodes;
  // [episode]: 1 when already labelled. Agent level: never selected again. Team level: no
  // restriction (an episode may be in several pairs); only `asked` is excluded.
  std::vector<uint8_t> labelled;
  // rewards[(k * episodes.size() + e) * agents + i]: member k's predicted reward of agent i of
  // episodes[e]; finite.
  std::vector<float> rewards;
  // Team level: pairs of pool episodes already asked (either order), never proposed again. Empty at
  // agent level, where `labelled` says what was asked.
  std::vector<Query> asked;

  float Reward(int member, std::size_t episode, int agent) const {
    return rewards[(static_cast<std::size_t>(member) * episodes.size() + episode) * agents + agent];
  }
};

// Two distinct episodes of a pool as positions in SelectionInput::episodes.
struct EpisodePair {
  std::size_t first = 0;
  std::size_t second = 0;
};

// What is left to ask: unlabelled episodes (agent level), or pairs of distinct episodes not
// asked (team level: N(N-1)/2 less the distinct asked pairs). `input` must be valid (as Select()
// checks it).
uint64_t RemainingQueries(const SelectionInput& input);

// min(count, RemainingQueries(input)) distinct team-level pairs not asked before, drawn uniformly
// with `rng`, each in a random order. Costs O(count + asked) time and memory even on a pool of
// millions of pairs. `input` must be valid.
std::vector<EpisodePair> DrawUnaskedPairs(const SelectionInput& input, std::size_t count, Rng& rng);

class QuerySelector : public Component {
 public:
  static constexpr const char* kInterfaceName = "query_selector";
  ~QuerySelector() override;

  // The next `batch` (>= 1) queries, most wanted first: exactly min(batch, RemainingQueries())
  // distinct ones, only unlabelled episodes at agent level, never an asked pair at team level;
  // the same for the same input and `seed`. Throws ConfigError, one line naming the problem, for
  // an invalid input (sizes, non-finite rewards, repeated ids, asked pairs outside the pool,
  // members < MinimumMembers()); Error when the plugin returns queries that break this contract.
  std::vector<Query> Select(const SelectionInput& input, int batch, uint64_t seed) const;

  // The fewest ensemble members the selector can work with: 2 for one that measures the members'
  // disagreement (an ensemble of 1 has none), else 1.
  int MinimumMembers() const { return DoMinimumMembers(); }

 protected:
  // Called with a checked input; returns the queries as Select() promises them.
  virtual std::vector<Query> DoSelect(const SelectionInput& input, int batch, uint64_t seed) const = 0;
  virtual int DoMinimumMembers() const { return 1; }
};

}  // namespace prefmarl
