#include "prefmarl/core/feedback.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/random.hpp"

namespace prefmarl {
namespace {

// A record of `verdicts` ("gpp" = good, poor, poor).
LabelRecord Record(int64_t episode, const std::string& verdicts) {
  LabelRecord r;
  r.episode = episode;
  r.criterion = "test";
  r.source = "test";
  for (const char c : verdicts) r.agents.push_back({c == 'g' ? Verdict::kGood : Verdict::kPoor, {}});
  return r;
}

// `n` records of 5 agents with pseudo-random verdicts. Their episode ids (1000 + 7 i) differ
// from their positions, so that code mixing up ids and indices fails these tests.
std::vector<LabelRecord> RandomRecords(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<LabelRecord> records;
  for (int i = 0; i < n; ++i) {
    std::string verdicts;
    for (int a = 0; a < 5; ++a) verdicts += rng.Uniform() < 0.6 ? 'g' : 'p';
    records.push_back(Record(1000 + 7 * i, verdicts));
  }
  return records;
}

TEST(FeedbackTest, AgentLevelPairsAreEveryGoodOverEveryPoorWithinAnEpisode) {
  const std::vector<LabelRecord> records = {Record(3, "gpg"), Record(4, "ggg"), Record(5, "ppp"), Record(6, "pg")};
  const auto pairs = AgentLevelPairs(records);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], PreferencePair::Agents(3, 0, 1));
  EXPECT_EQ(pairs[1], PreferencePair::Agents(3, 2, 1));
  EXPECT_EQ(pairs[2], PreferencePair::Agents(6, 1, 0));
}

// Episode 3's good agents 0 and 2 over episode 6's poor agent 0, episode 6's good agent 1 over
// episode 3's poor agent 1; never two agents of one episode, each agent once however many pairs
// name it. A team-level pair is refused.
TEST(FeedbackTest, CrossEpisodePairsSetEveryGoodAgentOverThePoorAgentsOfOtherEpisodes) {
  const std::vector<LabelRecord> records = {Record(3, "gpg"), Record(4, "ggg"), Record(6, "pg")};
  const auto pairs = CrossEpisodePairs(AgentLevelPairs(records));
  const auto across = [](int64_t a, int32_t good, int64_t b, int32_t poor) {
    return PreferencePair{FeedbackLevel::kAgent, a, b, good, poor};
  };
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], across(3, 0, 6, 0));
  EXPECT_EQ(pairs[1], across(3, 2, 6, 0));
  EXPECT_EQ(pairs[2], across(6, 1, 3, 1));
  const auto one_episode = AgentLevelPairs(std::vector<LabelRecord>{Record(5, "ggpp")});
  EXPECT_TRUE(CrossEpisodePairs(one_episode).empty());
  const std::vector<PreferencePair> team = {PreferencePair::Teams(3, 6)};
  EXPECT_THROW(CrossEpisodePairs(team), ConfigError);
}

TEST(FeedbackTest, TeamLevelPairsMatchTheCountAndPreferTheHigherShare) {
  const auto records = RandomRecords(200, 1);
  const std::size_t count = AgentLevelPairs(records).size();
  const auto pairs = TeamLevelPairs(records, count, 42);
  ASSERT_EQ(pairs.size(), count);
  std::map<int64_t, double> share_of_episode;
  for (const auto& r : records) share_of_episode[r.episode] = r.TeamShare();
  std::set<std::pair<int64_t, int64_t>> distinct;
  for (const auto& p : pairs) {
    ASSERT_EQ(p.level, FeedbackLevel::kTeam);
    ASSERT_NE(p.better_episode, p.worse_episode);
    EXPECT_EQ(p.better_agent, -1);
    ASSERT_TRUE(share_of_episode.count(p.better_episode) && share_of_episode.count(p.worse_episode))
        << "a pair names episodes " << p.better_episode << ", " << p.worse_episode << " that are not in the pool";
    EXPECT_GT(share_of_episode.at(p.better_episode), share_of_episode.at(p.worse_episode));
    distinct.insert({std::min(p.better_episode, p.worse_episode), std::max(p.better_episode, p.worse_episode)});
  }
  EXPECT_EQ(distinct.size(), count);
  // Reproducible from the seed, different with another.
  const auto again = TeamLevelPairs(records, count, 42);
  const auto other = TeamLevelPairs(records, count, 43);
  bool same = true, differs = false;
  for (std::size_t i = 0; i < count; ++i) {
    same = same && again[i] == pairs[i];
    differs = differs || !(other[i] == pairs[i]);
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
}

TEST(FeedbackTest, TiedEpisodesGiveNoTeamPairs) {
  // Shares 1/2, 2/4, 1, 1: untied pairs are (0,2), (0,3), (1,2), (1,3) only; 2/4 ties with 1/2.
  const std::vector<LabelRecord> records = {Record(0, "gp"), Record(1, "ggpp"), Record(2, "g"), Record(3, "gg")};
  const auto all = TeamLevelPairs(records, 4, 7);
  std::set<std::pair<int64_t, int64_t>> got;
  for (const auto& p : all) got.insert({p.better_episode, p.worse_episode});
  EXPECT_EQ(got, (std::set<std::pair<int64_t, int64_t>>{{2, 0}, {3, 0}, {2, 1}, {3, 1}}));
  try {
    TeamLevelPairs(records, 5, 7);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("only 4 pairs with unequal team shares"), std::string::npos) << e.what();
  }
  const std::vector<LabelRecord> twice = {Record(0, "g"), Record(0, "p")};
  EXPECT_THROW(TeamLevelPairs(twice, 1, 7), ConfigError);
}

TEST(FeedbackTest, SplitIsEightyTwentyFixedAndOrderIndependent) {
  std::vector<int64_t> ids;
  for (int64_t i = 0; i < 1000; ++i) ids.push_back(i * 3);
  const EpisodeSplit split = SplitByEpisode(ids);
  EXPECT_EQ(split.train.size(), 800u);
  EXPECT_EQ(split.eval.size(), 200u);
  std::vector<int64_t> reversed(ids.rbegin(), ids.rend());
  const EpisodeSplit again = SplitByEpisode(reversed);
  EXPECT_EQ(again.train, split.train);
  EXPECT_EQ(again.eval, split.eval);
  std::set<int64_t> all(split.train.begin(), split.train.end());
  all.insert(split.eval.begin(), split.eval.end());
  EXPECT_EQ(all.size(), 1000u);
  EXPECT_TRUE(split.IsTrain(split.train[17]));
  EXPECT_FALSE(split.IsTrain(split.eval[3]));
  // Not simply the first 800 ids.
  EXPECT_NE(split.train.back(), 799 * 3);
  EXPECT_NE(SplitByEpisode(ids, kTrainFraction, kSplitSeed + 1).train, split.train);
  EXPECT_THROW(SplitByEpisode(ids, 1.5), ConfigError);
}

TEST(FeedbackTest, TheGroupSplitKeepsTheEpisodesOfAPairOnOneSide) {
  // Pairs of consecutive episodes (as label-server --level team makes them), a chain 100-101-102,
  // and episodes in no pair.
  std::vector<PreferencePair> pairs;
  std::vector<int64_t> ids;
  for (int64_t k = 0; k < 40; k += 2) pairs.push_back(PreferencePair::Teams(k + 1, k));
  pairs.push_back(PreferencePair::Teams(100, 101));
  pairs.push_back(PreferencePair::Teams(102, 101));
  for (int64_t id = 0; id < 40; ++id) ids.push_back(id);
  for (int64_t id : {100, 101, 102, 200, 201}) ids.push_back(id);
  const EpisodeSplit split = SplitByEpisodeGroup(pairs, ids);
  EXPECT_EQ(split.train.size() + split.eval.size(), ids.size());
  for (const auto& p : pairs) EXPECT_EQ(split.IsTrain(p.better_episode), split.IsTrain(p.worse_episode)) << p.better_episode;
  // 20 + 1 + 2 groups: round(0.8 x 23) = 18 of them train.
  std::set<int64_t> train_groups;
  for (const int64_t id : split.train) train_groups.insert(id < 40 ? id / 2 * 2 : id >= 200 ? id : 100);
  EXPECT_EQ(train_groups.size(), 18u);
  // Fixed by the seed, whatever the order of the pairs and ids.
  std::reverse(pairs.begin(), pairs.end());
  std::reverse(ids.begin(), ids.end());
  EXPECT_EQ(SplitByEpisodeGroup(pairs, ids).train, split.train);
  EXPECT_NE(SplitByEpisodeGroup(pairs, ids, kTrainFraction, 7).train, split.train);
}

TEST(FeedbackTest, NoiseFlipsExactlyRoundPNOfTheTrainingLabelsOnly) {
  const std::vector<LabelRecord> clean = RandomRecords(100, 3);
  std::vector<int64_t> ids;
  for (const auto& r : clean) ids.push_back(r.episode);
  const EpisodeSplit split = SplitByEpisode(ids);
  const std::size_t n_train = split.train.size() * 5;  // 400 agent labels
  for (const double p : {0.0, 0.01, 0.05, 0.10}) {
    SCOPED_TRACE(p);
    std::vector<LabelRecord> noisy = clean;
    const std::size_t flipped = FlipAgentLabels(noisy, split, p, 11);
    EXPECT_EQ(flipped, static_cast<std::size_t>(std::llround(p * n_train)));
    std::size_t changed = 0;
    for (std::size_t r = 0; r < clean.size(); ++r) {
      for (std::size_t a = 0; a < 5; ++a) {
        const bool differs = noisy[r].agents[a].verdict != clean[r].agents[a].verdict;
        if (!split.IsTrain(clean[r].episode)) {
          EXPECT_FALSE(differs) << "evaluation episode " << clean[r].episode << " was corrupted";
        }
        changed += differs;
        EXPECT_EQ(differs, !noisy[r].agents[a].evidence.empty() && noisy[r].agents[a].evidence.back().kind == "noise_flip");
      }
    }
    EXPECT_EQ(changed, flipped);
    std::vector<LabelRecord> again = clean;
    FlipAgentLabels(again, split, p, 11);
    for (std::size_t r = 0; r < clean.size(); ++r) {
      for (std::size_t a = 0; a < 5; ++a) EXPECT_EQ(again[r].agents[a].verdict, noisy[r].agents[a].verdict);
    }
  }
  std::vector<LabelRecord> copy = clean;
  EXPECT_THROW(FlipAgentLabels(copy, split, -0.1, 1), ConfigError);
  EXPECT_EQ(NoiseFlipCount(0.05, 10), 1u);  // 0.5 rounds away from zero
  EXPECT_EQ(NoiseFlipCount(0.01, 149), 1u);
  EXPECT_EQ(NoiseFlipCount(0.01, 150), 2u);
}

TEST(FeedbackTest, TeamNoiseSwapsExactlyRoundPNPairs) {
  std::vector<PreferencePair> pairs;
  for (int64_t i = 0; i < 250; ++i) pairs.push_back(PreferencePair::Teams(2 * i, 2 * i + 1));
  std::vector<PreferencePair> noisy = pairs;
  EXPECT_EQ(FlipTeamPairs(noisy, 0.10, 5), 25u);
  int swapped = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (noisy[i].better_episode == pairs[i].worse_episode && noisy[i].worse_episode == pairs[i].better_episode) ++swapped;
    else EXPECT_EQ(noisy[i], pairs[i]);
  }
  EXPECT_EQ(swapped, 25);
}

TEST(FeedbackTest, SatisfactionIsTheMeanEpisodeShareWithAnInterval) {
  const std::vector<LabelRecord> records = {Record(0, "gggg"), Record(1, "gp"), Record(2, "pppp"), Record(3, "ggpp")};
  EXPECT_DOUBLE_EQ(PreferenceSatisfaction(records), (1.0 + 0.5 + 0.0 + 0.5) / 4.0);
  const SatisfactionStats stats = SummarizeSatisfaction(records);
  EXPECT_EQ(stats.episodes, 4u);
  EXPECT_EQ(stats.agents, 14u);
  EXPECT_EQ(stats.good_agents, 7u);
  EXPECT_EQ(stats.agent_pairs, 0u + 1u + 0u + 4u);
  EXPECT_EQ(stats.no_pair_episodes, 2u);
  EXPECT_DOUBLE_EQ(stats.NoPairShare(), 0.5);
  // Sample sd of {1, .5, 0, .5} is sqrt(1/6); half width 1.96 * sqrt(1/6) / 2.
  const double half = 1.96 * std::sqrt(1.0 / 6.0) / 2.0;
  EXPECT_NEAR(stats.ci_low, 0.5 - half, 1e-12);
  EXPECT_NEAR(stats.ci_high, 0.5 + half, 1e-12);
  EXPECT_NE(stats.BriefReport().find("satisfaction 50.0 %"), std::string::npos) << stats.BriefReport();
  EXPECT_TRUE(std::isnan(SummarizeSatisfaction(std::vector<LabelRecord>{Record(0, "g")}).ci_low));
}

}  // namespace
}  // namespace prefmarl
