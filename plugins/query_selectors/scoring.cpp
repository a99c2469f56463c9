// The uncertainty scores and the ranking of scoring.hpp.
#include "scoring.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace prefmarl::selectors {

Uncertainty UncertaintyFromString(const std::string& text) {  // choices checked by Params
  if (text == "pair_error") return Uncertainty::kPairError;
  return text == "entropy" ? Uncertainty::kEntropy : Uncertainty::kDisagreement;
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
  if (input.level != FeedbackLevel::kTeam) {
    if (uncertainty == Uncertainty::kPairError) good_ = GoodProbabilities(input);
    return;
  }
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
// Binary entropy in nats; 0 at 0 and 1.
double Entropy(double p) {
  if (p <= 0.0 || p >= 1.0) return 0.0;
  return -p * std::log(p) - (1.0 - p) * std::log1p(-p);
}
// Density of N(mean, variance) at x, up to the factor 1 / sqrt(2 pi) both components share.
double Normal(double x, double mean, double variance) {
  return std::exp(-0.5 * (x - mean) * (x - mean) / variance) / std::sqrt(variance);
}
}  // namespace

std::vector<double> GoodProbabilities(const SelectionInput& input) {
  const std::size_t agents = static_cast<std::size_t>(input.agents), count = input.episodes.size() * agents;
  std::vector<double> x(count, 0.0);
  for (std::size_t e = 0; e < input.episodes.size(); ++e) {
    for (std::size_t i = 0; i < agents; ++i) {
      for (int k = 0; k < input.members; ++k) x[e * agents + i] += input.Reward(k, e, static_cast<int>(i)) / input.members;
    }
  }
  std::vector<double> good(count, 0.5);
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(count);
  double variance = 0.0;
  for (const double v : x) variance += (v - mean) * (v - mean) / static_cast<double>(count);
  if (!(variance > 0.0)) return good;
  // Started from the two halves of the pool about its mean; a floor on the variances keeps a
  // component from collapsing onto one value.
  const double floor = 1e-6 * variance;
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  double low_mean = sorted[count / 4], high_mean = sorted[(3 * count) / 4];
  double low_variance = variance / 4.0, high_variance = variance / 4.0, high_weight = 0.5;
  if (!(high_mean > low_mean)) {
    low_mean = mean - std::sqrt(variance) / 2.0;
    high_mean = mean + std::sqrt(variance) / 2.0;
  }
  constexpr int kIterations = 100;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    double weight = 0.0, high_sum = 0.0, low_sum = 0.0;
    for (std::size_t a = 0; a < count; ++a) {
      const double h = high_weight * Normal(x[a], high_mean, high_variance);
      const double l = (1.0 - high_weight) * Normal(x[a], low_mean, low_variance);
      good[a] = h + l > 0.0 ? h / (h + l) : (x[a] > mean ? 1.0 : 0.0);
      weight += good[a];
      high_sum += good[a] * x[a];
      low_sum += (1.0 - good[a]) * x[a];
    }
    const double low_weight = static_cast<double>(count) - weight;
    if (weight <= 0.0 || low_weight <= 0.0) break;  // one group: stop at the means so far
    high_mean = high_sum / weight;
    low_mean = low_sum / low_weight;
    double high_squares = 0.0, low_squares = 0.0;
    for (std::size_t a = 0; a < count; ++a) {
      high_squares += good[a] * (x[a] - high_mean) * (x[a] - high_mean);
      low_squares += (1.0 - good[a]) * (x[a] - low_mean) * (x[a] - low_mean);
    }
    high_variance = std::max(high_squares / weight, floor);
    low_variance = std::max(low_squares / low_weight, floor);
    high_weight = weight / static_cast<double>(count);
  }
  // The boundary between the groups, midway between their means; an agent's chance of "good" is
  // the Bradley-Terry probability that it beats an agent on the boundary. (The posteriors of the
  // mixture itself would be near 0 or 1 wherever the groups are tight, even for an agent between them.)
  const double boundary = (high_mean + low_mean) / 2.0;
  for (std::size_t a = 0; a < count; ++a) good[a] = Sigmoid(x[a] - boundary);
  return good;
}

double UncertaintyScorer::Measure() const {
  const double count = static_cast<double>(probability_.size());
  const double mean = std::accumulate(probability_.begin(), probability_.end(), 0.0) / count;
  if (uncertainty_ != Uncertainty::kDisagreement) return Entropy(mean);
  double squares = 0.0;
  for (const double p : probability_) squares += (p - mean) * (p - mean);
  return std::sqrt(squares / count);
}

double UncertaintyScorer::Episode(std::size_t e) {
  double total = 0.0, highest = 0.0;
  int pairs = 0;
  const std::size_t agents = static_cast<std::size_t>(input_.agents);
  for (int i = 0; i < input_.agents; ++i) {
    for (int j = i + 1; j < input_.agents; ++j) {
      for (int k = 0; k < input_.members; ++k) {
        probability_[static_cast<std::size_t>(k)] = Sigmoid(static_cast<double>(input_.Reward(k, e, i)) - input_.Reward(k, e, j));
      }
      double value = 0.0;
      if (uncertainty_ == Uncertainty::kPairError) {
        // The label gives a training pair only where the verdicts split the pursuers; the model
        // learns from it what it gets wrong: the mean probability of the other order.
        const double pi = good_[e * agents + static_cast<std::size_t>(i)], pj = good_[e * agents + static_cast<std::size_t>(j)];
        const double i_above =
            std::accumulate(probability_.begin(), probability_.end(), 0.0) / static_cast<double>(probability_.size());
        value = pi * (1.0 - pj) * (1.0 - i_above) + pj * (1.0 - pi) * i_above;
      } else {
        value = Measure();
      }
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
