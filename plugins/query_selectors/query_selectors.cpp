// The query selectors (query_selector.hpp; formulas in docs/feedback_efficiency.md, "Query
// selection"): uniform, disagreement, entropy, pair_error, and kcenter, which spreads an
// uncertain batch.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/query_selector.hpp"
#include "scoring.hpp"

namespace prefmarl::selectors {
namespace {

class Uniform final : public QuerySelector {
 public:
  explicit Uniform(const Params&) {}

 protected:
  std::vector<Query> DoSelect(const SelectionInput& input, int batch, uint64_t seed) const override {
    Rng rng(seed);
    std::vector<Query> queries;
    if (input.level == FeedbackLevel::kTeam) {
      for (const EpisodePair& pair : DrawUnaskedPairs(input, static_cast<std::size_t>(batch), rng)) {
        queries.push_back(PairQuery(input, pair));
      }
      return queries;
    }
    // Equal scores are ranked in a random order: the first `batch` are a uniform draw.
    const std::vector<std::size_t> pool = UnlabelledPositions(input);
    const std::vector<double> equal(pool.size(), 0.0);
    for (const std::size_t j : HighestScores(equal, static_cast<std::size_t>(batch), rng)) {
      queries.push_back(EpisodeQuery(input, pool[j]));
    }
    return queries;
  }
};

// disagreement, entropy and pair_error: the most uncertain queries, every unlabelled episode
// scored at agent level, a uniform draw of candidates x batch unasked pairs at team level.
class MostUncertain final : public QuerySelector {
 public:
  MostUncertain(const Params& params, Uncertainty uncertainty)
      : uncertainty_(uncertainty),
        combine_(CombineFromString(params.GetString("combine"))),
        candidates_(static_cast<std::size_t>(params.GetInt("candidates"))) {}

  static ParamSpecs Declare() {
    return {CombineSpec(),
            CandidatesSpec("team level: the multiple of the batch of unasked pairs drawn and scored (scoring all "
                           "N(N-1)/2 pairs of a large pool is out of reach)")};
  }

 protected:
  int DoMinimumMembers() const override { return uncertainty_ == Uncertainty::kDisagreement ? 2 : 1; }

  std::vector<Query> DoSelect(const SelectionInput& input, int batch, uint64_t seed) const override {
    Rng rng(seed);
    UncertaintyScorer scorer(input, uncertainty_, combine_);
    std::vector<Query> queries;
    if (input.level == FeedbackLevel::kTeam) {
      const std::vector<EpisodePair> pairs = DrawUnaskedPairs(input, candidates_ * static_cast<std::size_t>(batch), rng);
      std::vector<double> scores(pairs.size());
      for (std::size_t c = 0; c < pairs.size(); ++c) scores[c] = scorer.Pair(pairs[c].first, pairs[c].second);
      for (const std::size_t c : HighestScores(scores, static_cast<std::size_t>(batch), rng)) {
        queries.push_back(PairQuery(input, pairs[c]));
      }
      return queries;
    }
    const std::vector<std::size_t> pool = UnlabelledPositions(input);
    std::vector<double> scores(pool.size());
    for (std::size_t j = 0; j < pool.size(); ++j) scores[j] = scorer.Episode(pool[j]);
    for (const std::size_t j : HighestScores(scores, static_cast<std::size_t>(batch), rng)) {
      queries.push_back(EpisodeQuery(input, pool[j]));
    }
    return queries;
  }

 private:
  Uncertainty uncertainty_;
  Combine combine_;
  std::size_t candidates_;
};

// [e * width + d]: coordinate d of episode position e's point.
struct EpisodeFeatures {
  std::vector<double> values;
  std::size_t width = 0;
  double SquaredDistance(std::size_t a, std::size_t b) const {
    double sum = 0.0;
    for (std::size_t d = 0; d < width; ++d) {
      const double gap = values[a * width + d] - values[b * width + d];
      sum += gap * gap;
    }
    return sum;
  }
};

// Greedy k-center (farthest-first) among the most uncertain candidates, the queries asked so far
// as the first centres: B-Pref's k-center disagreement sampling, on the rewards the members
// predict rather than on raw observations.
class KCenter final : public QuerySelector {
 public:
  explicit KCenter(const Params& params)
      : uncertainty_(UncertaintyFromString(params.GetString("uncertainty"))),
        combine_(CombineFromString(params.GetString("combine"))),
        candidates_(static_cast<std::size_t>(params.GetInt("candidates"))),
        every_member_(params.GetString("features") == "members") {}

  static ParamSpecs Declare() {
    return {ParamSpec::String("uncertainty", "disagreement", "what makes a candidate: the members' spread "
                                                             "(needs 2 members) or the entropy of their mean")
                .Choices({"disagreement", "entropy"}),
            CombineSpec(),
            CandidatesSpec("the shortlist the batch is spread over: the candidates x batch most uncertain unlabelled "
                           "episodes (agent level), or pairs among twice as many unasked ones drawn (team level)"),
            ParamSpec::String("features", "mean", "an episode's point: its pursuers' rewards sorted, of the members' "
                                                  "mean or of every member, each coordinate standardised over the pool")
                .Choices({"mean", "members"})};
  }

 protected:
  int DoMinimumMembers() const override { return uncertainty_ == Uncertainty::kDisagreement ? 2 : 1; }

  std::vector<Query> DoSelect(const SelectionInput& input, int batch, uint64_t seed) const override {
    Rng rng(seed);
    const bool team = input.level == FeedbackLevel::kTeam;
    const std::size_t shortlist_size = candidates_ * static_cast<std::size_t>(batch);
    UncertaintyScorer scorer(input, uncertainty_, combine_);
    // Candidates and centres as pairs of positions; at agent level `second` repeats `first`.
    std::vector<EpisodePair> shortlist, drawn;
    std::vector<double> scores;
    if (team) {
      drawn = DrawUnaskedPairs(input, 2 * shortlist_size, rng);
      for (const EpisodePair& pair : drawn) scores.push_back(scorer.Pair(pair.first, pair.second));
    } else {
      for (const std::size_t e : UnlabelledPositions(input)) {
        drawn.push_back({e, e});
        scores.push_back(scorer.Episode(e));
      }
    }
    for (const std::size_t c : HighestScores(scores, shortlist_size, rng)) shortlist.push_back(drawn[c]);

    const EpisodeFeatures features = Features(input);
    std::vector<EpisodePair> centres;
    if (team) {
      std::unordered_map<int64_t, std::size_t> position;
      for (std::size_t e = 0; e < input.episodes.size(); ++e) position.emplace(input.episodes[e], e);
      for (const Query& q : input.asked) centres.push_back(Oriented(input, {position.at(q.episode), position.at(q.other)}));
    } else {
      for (std::size_t e = 0; e < input.episodes.size(); ++e) {
        if (input.labelled[e]) centres.push_back({e, e});
      }
    }
    std::vector<EpisodePair> points(shortlist.size());
    for (std::size_t c = 0; c < shortlist.size(); ++c) points[c] = team ? Oriented(input, shortlist[c]) : shortlist[c];
    const auto distance = [&](const EpisodePair& x, const EpisodePair& y) {
      double d = features.SquaredDistance(x.first, y.first);
      if (team) d += features.SquaredDistance(x.second, y.second);
      return d;
    };

    // nearest[c]: squared distance from candidate c to its nearest centre; with no centre yet the
    // first pick is the most uncertain candidate (the shortlist is in order of uncertainty).
    std::vector<double> nearest(points.size(), std::numeric_limits<double>::infinity());
    for (const EpisodePair& centre : centres) {
      for (std::size_t c = 0; c < points.size(); ++c) nearest[c] = std::min(nearest[c], distance(points[c], centre));
    }
    std::vector<uint8_t> chosen(points.size(), 0);
    std::vector<Query> queries;
    const std::size_t picks = std::min(points.size(), static_cast<std::size_t>(batch));
    for (std::size_t pick = 0; pick < picks; ++pick) {
      std::size_t best = points.size();
      for (std::size_t c = 0; c < points.size(); ++c) {
        if (!chosen[c] && (best == points.size() || nearest[c] > nearest[best])) best = c;
      }
      chosen[best] = 1;
      queries.push_back(team ? PairQuery(input, shortlist[best]) : EpisodeQuery(input, shortlist[best].first));
      for (std::size_t c = 0; c < points.size(); ++c) nearest[c] = std::min(nearest[c], distance(points[c], points[best]));
    }
    return queries;
  }

 private:
  // Every episode's point: per block (the members' mean, or each member) the pursuers' rewards in descending order, since
  // pursuers are interchangeable; each coordinate then standardised over the pool so that no rank
  // decides the distance alone because its rewards spread more.
  EpisodeFeatures Features(const SelectionInput& input) const {
    const std::size_t n = input.episodes.size(), agents = static_cast<std::size_t>(input.agents);
    const std::size_t blocks = every_member_ ? static_cast<std::size_t>(input.members) : 1;
    const std::size_t width = blocks * agents;
    EpisodeFeatures features{std::vector<double>(n * width, 0.0), width};
    std::vector<double>& values = features.values;
    for (std::size_t e = 0; e < n; ++e) {
      for (std::size_t block = 0; block < blocks; ++block) {
        double* out = &values[e * width + block * agents];
        for (std::size_t i = 0; i < agents; ++i) {
          if (every_member_) {
            out[i] = input.Reward(static_cast<int>(block), e, static_cast<int>(i));
            continue;
          }
          for (int k = 0; k < input.members; ++k) out[i] += input.Reward(k, e, static_cast<int>(i)) / input.members;
        }
        std::sort(out, out + agents, [](double a, double b) { return a > b; });
      }
    }
    for (std::size_t d = 0; d < width; ++d) {
      double mean = 0.0, squares = 0.0;
      for (std::size_t e = 0; e < n; ++e) mean += values[e * width + d] / static_cast<double>(n);
      for (std::size_t e = 0; e < n; ++e) squares += (values[e * width + d] - mean) * (values[e * width + d] - mean);
      const double spread = std::sqrt(squares / static_cast<double>(n));
      for (std::size_t e = 0; e < n; ++e) values[e * width + d] = (values[e * width + d] - mean) / (spread > 0.0 ? spread : 1.0);
    }
    return features;
  }

  // A team pair's point puts the team the members rate higher on average first, so that (a, b)
  // and (b, a) are one point.
  static EpisodePair Oriented(const SelectionInput& input, EpisodePair pair) {
    const auto team_reward = [&](std::size_t e) {
      double sum = 0.0;
      for (int k = 0; k < input.members; ++k) {
        for (int i = 0; i < input.agents; ++i) sum += input.Reward(k, e, i);
      }
      return sum;
    };
    const double first = team_reward(pair.first), second = team_reward(pair.second);
    if (second > first || (second == first && pair.second < pair.first)) std::swap(pair.first, pair.second);
    return pair;
  }

  Uncertainty uncertainty_;
  Combine combine_;
  std::size_t candidates_;
  bool every_member_;
};

}  // namespace
}  // namespace prefmarl::selectors

PREFMARL_PLUGIN("query_selectors") {
  using namespace prefmarl;
  using selectors::MostUncertain;
  using selectors::Uncertainty;
  registrar.Add<QuerySelector>("uniform",
                               "Uniformly random unlabelled episodes (agent level) or unasked pairs of episodes (team level)",
                               ParamSpecs{}, [](const Params& p) { return std::make_unique<selectors::Uniform>(p); });
  registrar.Add<QuerySelector>("disagreement",
                               "Where the ensemble's members disagree most: the spread over members of the "
                               "Bradley-Terry probability between pursuers (or teams); needs 2 members",
                               MostUncertain::Declare(), [](const Params& p) {
                                 return std::make_unique<MostUncertain>(p, Uncertainty::kDisagreement);
                               });
  registrar.Add<QuerySelector>("entropy",
                               "Where the members' mean Bradley-Terry probability between pursuers (or teams) is "
                               "nearest 1/2: its binary entropy; works with 1 member",
                               MostUncertain::Declare(),
                               [](const Params& p) { return std::make_unique<MostUncertain>(p, Uncertainty::kEntropy); });
  registrar.Add<QuerySelector>("pair_error",
                               "Agent level: the model's expected error on the (good, poor) pairs an episode's "
                               "verdicts will give, the verdicts foreseen from its rewards read as a good and a poor "
                               "group; team level: as entropy; works with 1 member",
                               MostUncertain::Declare(), [](const Params& p) {
                                 return std::make_unique<MostUncertain>(p, Uncertainty::kPairError);
                               });
  registrar.Add<QuerySelector>("kcenter",
                               "A batch spread over the predicted rewards: greedy k-center among the most uncertain "
                               "candidates, the queries asked so far as the first centres",
                               selectors::KCenter::Declare(),
                               [](const Params& p) { return std::make_unique<selectors::KCenter>(p); });
}
