// The uncertainty scores and the ranking of scoring.hpp.
#include "scoring.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace prefmarl::selectors {

Uncertainty UncertaintyFromString(const std::string& text) {
  return text == "entropy" ? Uncertainty::kEntropy : Uncertainty::kDisagreement;  // choices checked by Params
}

Combine CombineFromString(const std::string& text) { return text == "max" ? Combine::kMax : Combine::kMean; }

ParamSpec CombineSpec() {
  return ParamSpec::String("combine", "mean",
                           "agent level: an episode's score from its pursuer pairs' (mean: the total a person's "
                           "verdicts settle at once; max: its single most uncertain pair)")
      .Choices({"mean", "max"});
}

ParamSpec CandidatesSpec(const std::string& doc) { return ParamSpec::Int("candidates", 10, doc).Min(1).Max(1000); }

UncertaintyScorer::UncertaintyScorer(const SelectionInput& input, Uncertainty uncertainty, Combine combine)
    : input_(input), uncertainty_(uncertainty), combine_(combine), probability_(static_cast<std::size_t>(input.members)) {
  if (input.level != FeedbackLevel::kTeam) return;
  const std::size_t n = input.episodes.size();
  team_.assign(static_cast<std::size_t>(input.members) * n, 0.0);
  for (int k = 0; k < input.members; ++k) {
    for (std::size_t e = 0; e < n; ++e) {
      double sum = 0.0;
      for (int i = 0; i < input.agents; ++i) sum += input.Reward(k, e, i);
      team_[static_cast<std::size_t>(k) * n + e] = sum;
    }
  }
}

namespace {
double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
}  // namespace

double UncertaintyScorer::Measure() const {
  const double count = static_cast<double>(probability_.size());
  const double mean = std::accumulate(probability_.begin(), probability_.end(), 0.0) / count;
  if (uncertainty_ == Uncertainty::kEntropy) {
    if (mean <= 0.0 || mean >= 1.0) return 0.0;
    return -mean * std::log(mean) - (1.0 - mean) * std::log1p(-mean);
  }
  double squares = 0.0;
  for (const double p : probability_) squares += (p - mean) * (p - mean);
  return std::sqrt(squares / count);
}

double UncertaintyScorer::Episode(std::size_t e) {
  double total = 0.0, highest = 0.0;
  int pairs = 0;
  for (int i = 0; i < input_.agents; ++i) {
    for (int j = i + 1; j < input_.agents; ++j) {
      for (int k = 0; k < input_.members; ++k) {
        probability_[static_cast<std::size_t>(k)] = Sigmoid(static_cast<double>(input_.Reward(k, e, i)) - input_.Reward(k, e, j));
      }
      const double value = Measure();
      total += value;
      highest = std::max(highest, value);
      ++pairs;
    }
  }
  if (pairs == 0) return 0.0;
  return combine_ == Combine::kMax ? highest : total / pairs;
}

double UncertaintyScorer::Pair(std::size_t a, std::size_t b) {
  const std::size_t n = input_.episodes.size();
  for (int k = 0; k < input_.members; ++k) {
    const std::size_t row = static_cast<std::size_t>(k) * n;
    probability_[static_cast<std::size_t>(k)] = Sigmoid(team_[row + a] - team_[row + b]);
  }
  return Measure();
}

std::vector<std::size_t> UnlabelledPositions(const SelectionInput& input) {
  std::vector<std::size_t> positions;
  for (std::size_t e = 0; e < input.episodes.size(); ++e) {
    if (!input.labelled[e]) positions.push_back(e);
  }
  return positions;
}

std::vector<std::size_t> HighestScores(std::span<const double> scores, std::size_t count, Rng& rng) {
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::vector<uint64_t> tie_break(scores.size());
  for (uint64_t& key : tie_break) key = rng.Next();
  count = std::min(count, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count), order.end(),
                    [&](std::size_t a, std::size_t b) {
                      return scores[a] != scores[b] ? scores[a] > scores[b] : tie_break[a] < tie_break[b];
                    });
  order.resize(count);
  return order;
}

}  // namespace prefmarl::selectors
