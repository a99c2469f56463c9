// What the selectors of this library share: the uncertainty of a query from the members'
// Bradley-Terry probabilities, and ranking candidates by it (docs/feedback_efficiency.md).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/params.hpp"
#include "prefmarl/core/query_selector.hpp"

namespace prefmarl::selectors {

// disagreement: the standard deviation over members of P_k = sigmoid(r_k(a) - r_k(b));
// entropy: the binary entropy (nats) of their mean; pair error: at agent level, for each pursuer
// pair, the chance that the verdicts split it one way (GoodProbabilities below) times the mean
// probability the model gives the other order, summed over both ways: the model's expected error
// on the training pairs the episode's label will give; at team level the entropy.
enum class Uncertainty { kDisagreement, kEntropy, kPairError };
// How an agent-level episode's score combines its pursuer pairs.
enum class Combine { kMean, kMax };

Uncertainty UncertaintyFromString(const std::string& text);
Combine CombineFromString(const std::string& text);

ParamSpec CombineSpec();
// `candidates`: the multiple of the batch a selector looks among (see the selector's summary).
ParamSpec CandidatesSpec(const std::string& doc);

// The probability that each agent of the pool gets the verdict "good" ([e * agents + i]), as the
// model's rewards tell it without any verdict. An agent-level reward model learns good above poor,
// so its rewards over a pool fall into a good and a poor group: a mixture of two normal
// distributions fitted (EM) to the members' mean reward r of every agent of the pool places the
// boundary b midway between the two means, and the chance is sigmoid(r - b), the model's
// Bradley-Terry probability that the agent beats one on the boundary. 1/2 for every agent when
// the rewards do not spread at all.
std::vector<double> GoodProbabilities(const SelectionInput& input);

// Scores queries of one input; holds the per-member buffers so that scoring allocates nothing.
class UncertaintyScorer {
 public:
  UncertaintyScorer(const SelectionInput& input, Uncertainty uncertainty, Combine combine);

  // Agent level: the combination over the pursuer pairs (i < j) of episode position `e` of the
  // pairs' uncertainties; 0 for an episode with one pursuer.
  double Episode(std::size_t e);
  // Team level: the uncertainty of team a against team b, a team's reward being the sum of its
  // agents' (as the reward models train on team pairs).
  double Pair(std::size_t a, std::size_t b);

 private:
  // Uncertainty of the probabilities in probability_.
  double Measure() const;

  const SelectionInput& input_;
  Uncertainty uncertainty_;
  Combine combine_;
  std::vector<double> good_;         // pair error, agent level: GoodProbabilities(input)
  std::vector<double> team_;         // [k * N + e]: member k's team reward of episode e
  std::vector<double> probability_;  // [k]
};

// Every unlabelled episode's position (agent level), in pool order.
std::vector<std::size_t> UnlabelledPositions(const SelectionInput& input);

// The positions 0..scores.size()-1 of the `count` highest scores, highest first; equal scores in
// an order drawn from `rng`, so that ties favour no part of the pool.
std::vector<std::size_t> HighestScores(std::span<const double> scores, std::size_t count, Rng& rng);

inline Query EpisodeQuery(const SelectionInput& input, std::size_t e) { return {input.episodes[e], -1}; }
inline Query PairQuery(const SelectionInput& input, const EpisodePair& pair) {
  return {input.episodes[pair.first], input.episodes[pair.second]};
}

}  // namespace prefmarl::selectors
