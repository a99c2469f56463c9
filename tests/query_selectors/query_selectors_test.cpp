// The query selectors of plugins/query_selectors on planted problems (what each one picks first),
// and the checks and pool helpers of query_selector.hpp. The conformance suite over every selector
// is tests/conformance.
#include <algorithm>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/testing/testing.hpp"

namespace prefmarl {
namespace {

std::shared_ptr<QuerySelector> Make(const std::string& name, const std::string& params = "{}") {
  return testing::Create<QuerySelector>(name, params);
}

// A pool of `count` episodes with ids 1000 + e, nothing labelled, every reward 0.
SelectionInput Pool(FeedbackLevel level, int members, int agents, std::size_t count) {
  SelectionInput input;
  input.level = level;
  input.members = members;
  input.agents = agents;
  for (std::size_t e = 0; e < count; ++e) input.episodes.push_back(1000 + static_cast<int64_t>(e));
  input.labelled.assign(count, 0);
  input.rewards.assign(static_cast<std::size_t>(members) * count * agents, 0.0f);
  return input;
}

void SetReward(SelectionInput& input, int member, std::size_t e, int agent, double value) {
  input.rewards[(static_cast<std::size_t>(member) * input.episodes.size() + e) * input.agents + agent] = static_cast<float>(value);
}

// Sets every member's rewards of episode e to `rewards` (the members agree).
void SetAgreed(SelectionInput& input, std::size_t e, const std::vector<double>& rewards) {
  for (int k = 0; k < input.members; ++k) {
    for (int i = 0; i < input.agents; ++i) SetReward(input, k, e, i, rewards[static_cast<std::size_t>(i)]);
  }
}

std::set<int64_t> Episodes(const std::vector<Query>& queries) {
  std::set<int64_t> ids;
  for (const Query& q : queries) ids.insert(q.episode);
  return ids;
}

// Every 10th of 200 episodes is disputed: each member predicts its pursuers' rewards with its own
// large error; on the others the members agree within 0.01. 10 agreed episodes are labelled.
SelectionInput PlantedDisputes(FeedbackLevel level, std::set<int64_t>* disputed) {
  SelectionInput input = Pool(level, 5, 4, 200);
  Rng rng(42);
  for (std::size_t e = 0; e < 200; ++e) {
    const bool dispute = e % 10 == 3;
    if (dispute) disputed->insert(input.episodes[e]);
    for (int i = 0; i < 4; ++i) {
      const double truth = rng.Normal();
      for (int k = 0; k < 5; ++k) SetReward(input, k, e, i, truth + (dispute ? 3.0 : 0.01) * rng.Normal());
    }
  }
  if (level == FeedbackLevel::kAgent) {
    for (std::size_t e = 0; e < 100; e += 10) input.labelled[e] = 1;
  }
  return input;
}

TEST(Disagreement, PicksTheDisputedEpisodesBeforeUniformDoes) {
  std::set<int64_t> disputed;
  const SelectionInput input = PlantedDisputes(FeedbackLevel::kAgent, &disputed);
  EXPECT_EQ(Episodes(Make("disagreement")->Select(input, 20, 1)), disputed);
  EXPECT_EQ(Episodes(Make("disagreement", "{combine: max}")->Select(input, 20, 1)), disputed);
  EXPECT_EQ(Episodes(Make("kcenter", "{candidates: 1}")->Select(input, 20, 1)), disputed);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const std::set<int64_t> picked = Episodes(Make("uniform")->Select(input, 20, seed));
    std::vector<int64_t> hits;
    std::set_intersection(picked.begin(), picked.end(), disputed.begin(), disputed.end(), std::back_inserter(hits));
    EXPECT_LT(hits.size(), 10u) << "seed " << seed;  // 2 expected of 20 drawn among 190
  }
}

TEST(Disagreement, PicksTeamPairsWithADisputedEpisodeBeforeUniformDoes) {
  std::set<int64_t> disputed;
  const SelectionInput input = PlantedDisputes(FeedbackLevel::kTeam, &disputed);
  const auto with_dispute = [&](const std::vector<Query>& queries) {
    return std::count_if(queries.begin(), queries.end(),
                         [&](const Query& q) { return disputed.count(q.episode) || disputed.count(q.other); });
  };
  // Of 200 candidate pairs about 38 hold a disputed episode.
  EXPECT_EQ(with_dispute(Make("disagreement")->Select(input, 20, 3)), 20);
  EXPECT_LT(with_dispute(Make("uniform")->Select(input, 20, 3)), 12);  // 19 % of pairs: 4 expected
}

TEST(Disagreement, RefusesAnEnsembleOfOne) {
  SelectionInput input = Pool(FeedbackLevel::kAgent, 1, 3, 10);
  for (const char* name : {"disagreement", "kcenter"}) {
    try {
      Make(name)->Select(input, 2, 1);
      ADD_FAILURE() << name << " accepted one member";
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("query selector '") + name +
                                           "': needs an ensemble of at least 2 members (it measures their "
                                           "disagreement); it was given 1");
    }
  }
  EXPECT_EQ(Make("entropy")->Select(input, 2, 1).size(), 2u);
  EXPECT_EQ(Make("kcenter", "{uncertainty: entropy}")->MinimumMembers(), 1);
  EXPECT_EQ(Make("uniform")->MinimumMembers(), 1);
}

// Episodes 0-4: the members agree that the pursuers are equal (every P_k = 1/2: the highest
// entropy, no disagreement). 5-9: the members contradict each other. The rest: a clear order
// everyone agrees on.
SelectionInput EqualVersusDisputed() {
  SelectionInput input = Pool(FeedbackLevel::kAgent, 3, 3, 30);
  Rng rng(7);
  for (std::size_t e = 0; e < 30; ++e) {
    if (e < 5) {
      SetAgreed(input, e, {0.5, 0.5, 0.5});
    } else if (e < 10) {
      for (int k = 0; k < 3; ++k) {
        for (int i = 0; i < 3; ++i) SetReward(input, k, e, i, 4.0 * rng.Normal());
      }
    } else {
      SetAgreed(input, e, {0.0, 3.0 + rng.Uniform(), 6.0 + rng.Uniform()});
    }
  }
  return input;
}

TEST(Entropy, PicksWhatTheMeanCannotOrderWhereDisagreementPicksContradictions) {
  const SelectionInput input = EqualVersusDisputed();
  EXPECT_EQ(Episodes(Make("entropy")->Select(input, 5, 1)), (std::set<int64_t>{1000, 1001, 1002, 1003, 1004}));
  EXPECT_EQ(Episodes(Make("disagreement")->Select(input, 5, 1)), (std::set<int64_t>{1005, 1006, 1007, 1008, 1009}));
  // With one member entropy still ranks: the equal pursuers first.
  SelectionInput single = Pool(FeedbackLevel::kAgent, 1, 3, 30);
  for (std::size_t e = 0; e < 30; ++e) SetReward(single, 0, e, 2, e < 5 ? 0.0 : 5.0 + static_cast<double>(e));
  EXPECT_EQ(Episodes(Make("entropy")->Select(single, 5, 9)), (std::set<int64_t>{1000, 1001, 1002, 1003, 1004}));
}

TEST(Entropy, MaxFollowsTheMostUncertainPairAndMeanTheWholeEpisode) {
  // Episode 0: pursuers 0 and 1 tie (entropy ln 2), pursuer 2 is far ahead of both (entropy ~0):
  // max ln 2 = 0.69, mean 0.23. Episode 1: rewards 0, 1, 2: pairs of entropy 0.58, 0.37, 0.58:
  // max 0.58, mean 0.51. The other episodes are certain.
  SelectionInput input = Pool(FeedbackLevel::kAgent, 1, 3, 10);
  SetAgreed(input, 0, {0.0, 0.0, 10.0});
  SetAgreed(input, 1, {0.0, 1.0, 2.0});
  for (std::size_t e = 2; e < 10; ++e) SetAgreed(input, e, {0.0, 8.0, 16.0});
  EXPECT_EQ(Make("entropy", "{combine: max}")->Select(input, 1, 1), (std::vector<Query>{{1000, -1}}));
  EXPECT_EQ(Make("entropy", "{combine: mean}")->Select(input, 1, 1), (std::vector<Query>{{1001, -1}}));
}

// Three members; episodes 0 and 1 are near-duplicates (the same mean rewards) with the largest
// disagreement, episode 2 lies far from them with a little less, episode 3 (labelled in one test)
// sits beside 0 and 1; the rest are certain and near 0 and 1 too.
SelectionInput NearDuplicates() {
  SelectionInput input = Pool(FeedbackLevel::kAgent, 3, 3, 12);
  const auto disputed = [&](std::size_t e, const std::vector<double>& mean, double spread) {
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) SetReward(input, k, e, i, mean[static_cast<std::size_t>(i)] + spread * (k - 1) * (i - 1));
    }
  };
  disputed(0, {0.0, 1.0, 2.0}, 3.0);
  disputed(1, {0.0, 1.01, 2.0}, 2.9);
  disputed(2, {10.0, 11.0, 12.0}, 2.8);  // the same gaps as episode 0: only the spread differs
  disputed(3, {0.0, 1.0, 2.02}, 0.1);
  for (std::size_t e = 4; e < 12; ++e) SetAgreed(input, e, {0.1 * static_cast<double>(e), 1.0, 2.0});
  return input;
}

// 160 episodes of 3 pursuers whose rewards fall in a good group (about +3) and a poor one (about
// -3): 60 all good, 60 all poor, 20 clearly split (two good, one poor), and 20 whose pursuers sit
// between the groups (-0.2, 0, 0.2). Entropy takes the one-verdict episodes as uncertain (their
// pursuers are scored alike), though their labels give no pair; pair_error takes the 20 in between
// first, whose verdicts are as likely split as not and whose order the model barely knows.
TEST(PairError, PicksEpisodesWhoseLabelsGivePairsTheModelGetsWrong) {
  SelectionInput input = Pool(FeedbackLevel::kAgent, 1, 3, 160);
  std::set<int64_t> between, one_verdict;
  Rng rng(7);
  for (std::size_t e = 0; e < 160; ++e) {
    const double jitter = 0.05 * rng.Normal();
    if (e < 60) {
      SetAgreed(input, e, {3.0 + jitter, 3.0 - jitter, 3.0});
      one_verdict.insert(input.episodes[e]);
    } else if (e < 120) {
      SetAgreed(input, e, {-3.0 + jitter, -3.0 - jitter, -3.0});
      one_verdict.insert(input.episodes[e]);
    } else if (e < 140) {
      SetAgreed(input, e, {3.0 + jitter, 3.0, -3.0});
    } else {
      SetAgreed(input, e, {-0.2 + jitter, 0.0, 0.2});
      between.insert(input.episodes[e]);
    }
  }
  EXPECT_EQ(Episodes(Make("pair_error")->Select(input, 20, 1)), between);
  EXPECT_EQ(Episodes(Make("pair_error", "{combine: max}")->Select(input, 20, 1)), between);
  std::vector<int64_t> one_verdict_picked;
  const std::set<int64_t> by_entropy = Episodes(Make("entropy")->Select(input, 20, 1));
  std::set_intersection(by_entropy.begin(), by_entropy.end(), one_verdict.begin(), one_verdict.end(),
                        std::back_inserter(one_verdict_picked));
  EXPECT_FALSE(one_verdict_picked.empty());
  // With no spread at all the verdicts are a coin each: every episode alike, a uniform draw.
  const SelectionInput flat = Pool(FeedbackLevel::kAgent, 1, 3, 50);
  EXPECT_EQ(Make("pair_error")->Select(flat, 10, 3).size(), 10u);
}

TEST(KCenter, SpreadsTheBatchWhereGreedyUncertaintyPicksNearDuplicates) {
  const SelectionInput input = NearDuplicates();
  EXPECT_EQ(Make("disagreement")->Select(input, 2, 1), (std::vector<Query>{{1000, -1}, {1001, -1}}));
  // The shortlist (2 x batch) is episodes 0, 1, 2, 3: the first pick is the most uncertain, the
  // second the farthest from it.
  EXPECT_EQ(Make("kcenter", "{candidates: 2}")->Select(input, 2, 1), (std::vector<Query>{{1000, -1}, {1002, -1}}));
  EXPECT_EQ(Make("kcenter", "{candidates: 2, features: members}")->Select(input, 2, 1),
            (std::vector<Query>{{1000, -1}, {1002, -1}}));
}

TEST(KCenter, LabelledEpisodesAreTheFirstCentres) {
  SelectionInput input = NearDuplicates();
  input.labelled[3] = 1;  // beside episodes 0 and 1
  EXPECT_EQ(Make("disagreement")->Select(input, 1, 1), (std::vector<Query>{{1000, -1}}));
  EXPECT_EQ(Make("kcenter", "{candidates: 3}")->Select(input, 1, 1), (std::vector<Query>{{1002, -1}}));
}

TEST(KCenter, TeamLevelPrefersADistantPairToOneBesideAnAskedPair) {
  // Two pursuers; a team's reward sum / 2 + offset x (k - 1) for pursuer 0 and sum / 2 for pursuer
  // 1 under member k. Episodes 0-3 have the same mean rewards, 4 and 5 lie far from them. The
  // pair (2, 3) is the most disputed (member differences -4, 0, 4) and the same point as the asked
  // pair (0, 1); (4, 5) is almost as disputed (-3.8, 0, 3.8) and far from it.
  SelectionInput input = Pool(FeedbackLevel::kTeam, 3, 2, 6);
  const auto team = [&](std::size_t e, double sum, double offset) {
    for (int k = 0; k < 3; ++k) {
      SetReward(input, k, e, 0, sum / 2 + offset * (k - 1));
      SetReward(input, k, e, 1, sum / 2);
    }
  };
  team(0, 0.0, 0.0);
  team(1, 0.0, 0.0);
  team(2, 0.0, 2.0);
  team(3, 0.0, -2.0);
  team(4, 100.0, 1.9);
  team(5, 100.0, -1.9);
  input.asked = {{1000, 1001}};
  const auto unordered = [](const std::vector<Query>& queries) {
    std::set<std::pair<int64_t, int64_t>> pairs;
    for (const Query& q : queries) pairs.insert(std::minmax(q.episode, q.other));
    return pairs;
  };
  using Pairs = std::set<std::pair<int64_t, int64_t>>;
  // Enough candidates that all 14 unasked pairs are scored.
  EXPECT_EQ(unordered(Make("disagreement", "{candidates: 20}")->Select(input, 1, 1)), (Pairs{{1002, 1003}}));
  EXPECT_EQ(unordered(Make("kcenter", "{candidates: 4}")->Select(input, 1, 1)), (Pairs{{1004, 1005}}));
}

TEST(Uniform, DrawsEveryUnlabelledEpisodeAndOnlyThose) {
  SelectionInput input = Pool(FeedbackLevel::kAgent, 1, 2, 30);
  for (std::size_t e = 0; e < 30; e += 3) input.labelled[e] = 1;
  std::set<int64_t> seen;
  std::set<std::vector<int64_t>> batches;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    std::vector<int64_t> batch;
    for (const Query& q : Make("uniform")->Select(input, 4, seed)) batch.push_back(q.episode);
    seen.insert(batch.begin(), batch.end());
    batches.insert(batch);
  }
  EXPECT_EQ(seen.size(), 20u);
  for (std::size_t e = 0; e < 30; e += 3) EXPECT_EQ(seen.count(input.episodes[e]), 0u);
  EXPECT_GT(batches.size(), 90u) << "different seeds give the same batches";
}

TEST(DrawUnaskedPairs, DrawsDistinctUnaskedPairsInBothRegimes) {
  SelectionInput input = Pool(FeedbackLevel::kTeam, 1, 1, 6);  // 15 pairs
  input.asked = {{1000, 1001}, {1003, 1002}};
  EXPECT_EQ(RemainingQueries(input), 13u);
  for (const std::size_t count : {3u, 12u, 13u, 40u}) {  // rejection below half the free pairs, a list above
    Rng rng(count);
    std::set<std::pair<std::size_t, std::size_t>> pairs;
    for (const EpisodePair& pair : DrawUnaskedPairs(input, count, rng)) {
      EXPECT_NE(pair.first, pair.second);
      pairs.insert(std::minmax(pair.first, pair.second));
    }
    EXPECT_EQ(pairs.size(), std::min<std::size_t>(count, 13)) << count;
    EXPECT_EQ(pairs.count({0, 1}) + pairs.count({2, 3}), 0u) << count;
  }
  // A pool of a million pairs and more costs what is drawn.
  SelectionInput large = Pool(FeedbackLevel::kTeam, 1, 1, 100000);
  Rng rng(1);
  EXPECT_EQ(DrawUnaskedPairs(large, 50, rng).size(), 50u);
  EXPECT_EQ(RemainingQueries(large), 100000ull * 99999 / 2);
}

TEST(QuerySelectorInput, RefusalsNameTheProblem) {
  const auto refused = [](const SelectionInput& input, int batch) -> std::string {
    try {
      Make("uniform")->Select(input, batch, 1);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "accepted";
  };
  const SelectionInput good = Pool(FeedbackLevel::kTeam, 2, 3, 4);
  SelectionInput bad = good;
  bad.rewards.pop_back();
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': rewards has 23 values; 2 members x 4 episodes x 3 agents need 24");
  bad = good;
  bad.rewards[13] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': member 1's reward of agent 1 of episode 1000 is not finite (inf)");
  bad = good;
  bad.asked = {{1000, 77}};
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': asked pair (1000, 77) names episode 77, which is not in the pool");
  bad.asked = {{1002, 1002}};
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': asked pair (1002, 1002) is one episode twice");
  bad = good;
  bad.episodes[3] = 1001;
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': episode 1001 is in the pool twice");
  bad = good;
  bad.labelled.push_back(0);
  EXPECT_EQ(refused(bad, 1), "query selector 'uniform': labelled has 5 entries for 4 episodes");
  bad = good;
  bad.level = FeedbackLevel::kAgent;
  bad.asked = {{1000, 1001}};
  EXPECT_EQ(refused(bad, 1),
            "query selector 'uniform': asked must be empty at agent level, where labelled says which episodes were "
            "asked (it holds 1)");
  EXPECT_EQ(refused(good, 0), "query selector 'uniform': batch 0 is below 1");
}

}  // namespace
}  // namespace prefmarl
