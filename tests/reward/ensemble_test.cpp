// Reward-model ensembles (reward_ensemble.hpp): members that differ, a score that is their mean
// offline and online, member 0 equal to the single model of the same seed, one file that loads
// as the ensemble and refuses a damaged member, and the bootstrap drawing training episodes only.
#include <algorithm>
#include <map>
#include <tuple>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/testing/conformance.hpp"
#include "prefmarl/testing/testing.hpp"
#include "reward_problems.hpp"
#include "support/file_damage.hpp"
#include "support/process.hpp"

namespace prefmarl {
namespace {

// action_mix trained on 120 random episodes with planted labels (SmallProblemOptions: every epoch,
// large steps), with this seed.
constexpr uint64_t kSeed = 4;

struct Fitted {
  std::shared_ptr<RewardEnsemble> ensemble;
  RewardData data;
  RewardEnsembleSummary summary;
};

Fitted FitEnsemble(int size, bool bootstrap) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(120, 6);
  Fitted f;
  f.ensemble = std::make_shared<RewardEnsemble>(LoadedRegistry(), "action_mix", YAML::Node(), size);
  f.ensemble->Configure(UsvInputs(), kSeed);
  f.data = InMemoryData(*f.ensemble, records, LeftTurnLabels(records));
  RewardTrainingOptions options = SmallProblemOptions(3, kSeed);
  options.bootstrap = bootstrap;
  f.summary = TrainRewardEnsemble(*f.ensemble, f.data, options);
  return f;
}

TEST(RewardEnsemble, MembersDifferAndTheEnsembleScoresTheirMean) {
  const Fitted f = FitEnsemble(3, false);
  RewardEnsemble& ensemble = *f.ensemble;
  ASSERT_EQ(ensemble.Size(), 3);
  ASSERT_EQ(f.summary.members.size(), 3u);
  EXPECT_EQ(ensemble.ComponentName(), "action_mix");
  // Own initialisations and seeds: other weights and other rewards.
  const auto w0 = ensemble.Member(0).Network().Parameters(), w1 = ensemble.Member(1).Network().Parameters();
  EXPECT_FALSE(w0[0]->value.isApprox(w1[0]->value));
  const auto members = PredictMemberRewards(ensemble, f.data);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_NE(members[0], members[1]);
  EXPECT_NE(members[1], members[2]);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(members[k], f.summary.members[k].rewards) << "member " << k;
  // Score() is the mean, the same floats as MeanOfMembers and within rounding of the mean in double.
  const auto mean = PredictRewards(ensemble, f.data);
  EXPECT_EQ(mean, MeanOfMembers(members));
  EXPECT_EQ(mean, f.summary.ensemble.rewards);
  for (std::size_t e = 0; e < mean.size(); ++e) {
    for (std::size_t i = 0; i < mean[e].size(); ++i) {
      const double expected = (static_cast<double>(members[0][e][i]) + members[1][e][i] + members[2][e][i]) / 3.0;
      ASSERT_NEAR(mean[e][i], expected, 1e-5);
    }
  }
  // The ensemble's held-out figures and scale are the mean's, each member keeps its own.
  const RewardScores scores = ScoreRewards(f.data, mean);
  EXPECT_EQ(f.summary.ensemble.heldout.accuracy, scores.heldout.accuracy);
  EXPECT_EQ(f.summary.ensemble.heldout.pairs, scores.heldout.pairs);
  EXPECT_EQ(ensemble.Scale().mean, f.summary.ensemble.scale.mean);
  EXPECT_NE(ensemble.Scale().mean, ensemble.Member(0).Scale().mean);
  EXPECT_EQ(ensemble.Member(1).Scale().mean, f.summary.members[1].scale.mean);
  EXPECT_GT(f.summary.ensemble.heldout.accuracy, 0.8) << f.summary.ensemble.BriefReport();
  // Every member encodes what the ensemble encodes.
  const EpisodeRecord record = RandomEpisodes(1, 17).front();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(ensemble.Member(k).Encode(record).features, ensemble.Encode(record).features);
  EXPECT_THROW(ensemble.Member(3), std::out_of_range);
}

TEST(RewardEnsemble, MemberZeroIsTheSingleModelOfTheSameSeed) {
  const Fitted f = FitEnsemble(2, false);
  const std::vector<EpisodeRecord> records = RandomEpisodes(120, 6);
  auto single = LoadedRegistry().Create<RewardModel>("action_mix");
  single->Configure(UsvInputs(), kSeed);
  const RewardData data = InMemoryData(*single, records, LeftTurnLabels(records));
  const RewardTrainingSummary alone = TrainRewardModel(*single, data, SmallProblemOptions(3, kSeed));
  EXPECT_EQ(alone.rewards, f.summary.members[0].rewards);
  EXPECT_EQ(alone.heldout.accuracy, f.summary.members[0].heldout.accuracy);
  EXPECT_EQ(single->Scale().mean, f.ensemble->Member(0).Scale().mean);
  EXPECT_THROW(RewardEnsemble(LoadedRegistry(), "action_mix", YAML::Node(), 0), ConfigError);
}

TEST(RewardEnsemble, BootstrapResamplesTheTrainingEpisodesOnly) {
  const Fitted plain = FitEnsemble(2, false), bootstrapped = FitEnsemble(2, true);
  std::vector<int64_t> ids;
  for (const auto& e : plain.data.episodes) ids.push_back(e.id);
  const EpisodeSplit split = SplitByEpisode(ids);
  for (int k = 0; k < 2; ++k) {
    const RewardTrainingSummary& m = bootstrapped.summary.members[k];
    std::map<int64_t, int> pairs_per_episode, plain_pairs;
    for (const auto& pair : m.training_pairs) {
      ASSERT_TRUE(split.IsTrain(pair.better_episode)) << "a held-out episode in a training pair";
      ++pairs_per_episode[pair.better_episode];
    }
    for (const auto& pair : plain.summary.members[k].training_pairs) ++plain_pairs[pair.better_episode];
    // Drawn with replacement: some episodes count twice or more, some not at all.
    int repeated = 0, left_out = 0;
    for (const auto& [id, n] : plain_pairs) {
      repeated += pairs_per_episode[id] >= 2 * n;
      left_out += pairs_per_episode[id] == 0;
    }
    EXPECT_GT(repeated, 0) << "member " << k;
    EXPECT_GT(left_out, 0) << "member " << k;
    // The held-out split and the validation part are those of the run without it.
    EXPECT_EQ(m.heldout.pairs, plain.summary.members[k].heldout.pairs);
    EXPECT_EQ(m.validation_pairs, plain.summary.members[k].validation_pairs);
  }
  EXPECT_NE(bootstrapped.summary.members[0].training_pairs, bootstrapped.summary.members[1].training_pairs)
      << "each member draws its own resample";
}

TEST(RewardEnsemble, OneFileHoldsEveryMemberAndADamagedMemberIsRefused) {
  const Fitted f = FitEnsemble(3, false);
  const std::string path = testing::ProcessTempDir("reward_ensemble") + "/ensemble.h5";
  f.ensemble->Save(path, {{"criterion", "left_turns"}});
  const auto loaded = RewardModel::Load(path, LoadedRegistry());
  auto* ensemble = dynamic_cast<RewardEnsemble*>(loaded.get());
  ASSERT_NE(ensemble, nullptr);
  ASSERT_EQ(ensemble->Size(), 3);
  EXPECT_EQ(PredictRewards(*loaded, f.data), PredictRewards(*f.ensemble, f.data));
  EXPECT_EQ(PredictMemberRewards(*ensemble, f.data), PredictMemberRewards(*f.ensemble, f.data));
  EXPECT_EQ(ensemble->Scale().mean, f.ensemble->Scale().mean);
  EXPECT_EQ(ensemble->Scale().std, f.ensemble->Scale().std);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(ensemble->Member(k).Scale().std, f.ensemble->Member(k).Scale().std);
  EXPECT_EQ(RewardModel::ReadAttribute(path, "criterion"), "left_turns");

  // A single model's file loads as one model, as before ensembles.
  const std::string single_path = testing::ProcessTempDir("reward_ensemble") + "/single.h5";
  f.ensemble->Member(0).Save(single_path);
  const auto single = RewardModel::Load(single_path, LoadedRegistry());
  EXPECT_EQ(dynamic_cast<RewardEnsemble*>(single.get()), nullptr);
  EXPECT_EQ(PredictRewards(*single, f.data), PredictMemberRewards(*f.ensemble, f.data)[0]);

  // The low mantissa bytes of the first value of member 1's weight: still a finite number, so
  // only the checksum can tell.
  auto named = f.ensemble->Member(1).Network().NamedParameters();
  const auto weight = std::find_if(named.begin(), named.end(), [](const auto& p) { return p.first == "weight"; });
  ASSERT_NE(weight, named.end());
  testing::PatchArrayInFile(path, weight->second->value.data(), static_cast<std::size_t>(weight->second->value.size()), 0,
                            "\x5a\x5a");
  const std::string name = weight->first;
  try {
    RewardModel::Load(path, LoadedRegistry());
    FAIL() << "a damaged member loaded";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("member_1/network/" + name), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
}

// The suite every registered reward model passes (online rewards equal offline scores within
// 1e-5, a saved model scores the same, ...), on ensembles of the smallest models and of gnn_gru.
TEST(RewardEnsemble, PassesTheRewardModelConformanceSuite) {
  for (const auto& entry : std::vector<std::tuple<std::string, std::string, int>>{
           {"action_mix", "{}", 3}, {"lstm", "{hidden: 8, head_hidden: 8}", 3}, {"gnn_gru", "{}", 2}}) {
    // Read through `entry`, not a structured binding: clang 14 cannot capture one.
    ComponentChecks checks{"reward_model", std::get<0>(entry) + " ensemble", "", {}};
    checks.checks = CheckRewardModel(
        LoadedRegistry(),
        [&entry] {
          return std::make_shared<RewardEnsemble>(LoadedRegistry(), std::get<0>(entry), YAML::Load(std::get<1>(entry)),
                                                  std::get<2>(entry));
        },
        "usv_pursuit");
    EXPECT_TRUE(testing::AllChecksPass(checks));
  }
}

}  // namespace
}  // namespace prefmarl
