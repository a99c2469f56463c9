// The RewardModel conformance suite: every registered reward model must pass it. Contract checked:
// one score per agent, finite, independent of the batch it is scored in; online use (Begin /
// Observe / TerminalRewards) gives each agent exactly one reward, on the step its trajectory ends,
// equal to Score() of the recorded episode (1e-5); a saved model scores the same after Load(); a
// batch of another shape, an episode of another environment and an empty batch are refused.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "prefmarl/error.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/policy.hpp"
#include "prefmarl/reward_model.hpp"

namespace prefmarl {
namespace {

std::vector<std::string> RewardModelNames() {
  std::vector<std::string> names;
  for (const auto* info : LoadedRegistry().List(RewardModel::kInterfaceName)) names.push_back(info->name);
  return names;
}

std::string FirstEnvironment() { return LoadedRegistry().List("environment").front()->name; }

RewardModelInputs InputsOf(const Environment& env) {
  const EnvironmentSpec& s = env.Spec();
  return {env.ComponentName(), s.num_learning, s.num_agents, s.obs_size, s.num_actions};
}

// What one online pass saw: per (episode, agent) the rewards given, and the finished records.
struct OnlinePass {
  std::map<std::pair<int64_t, int>, std::vector<float>> rewards;
  std::map<int64_t, EpisodeRecord> records;
  int misplaced = 0;  // nonzero rewards where no trajectory ended
};

class RewardModelConformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    env_ = LoadedRegistry().Create<Environment>(FirstEnvironment(), YAML::Load("{num_envs: 6}"));
    model_ = MakeModel(InputsOf(*env_));
    // Input statistics from a first set of episodes, as training would fit them.
    const OnlinePass warmup = Play(nullptr, 11, 250);
    for (const auto& [id, record] : warmup.records) encoded_.push_back(model_->Encode(record));
    std::vector<const EncodedEpisode*> all;
    for (const auto& e : encoded_) all.push_back(&e);
    model_->FitInputStatistics(all);
  }

  std::shared_ptr<RewardModel> MakeModel(const RewardModelInputs& inputs) const {
    auto model = LoadedRegistry().Create<RewardModel>(GetParam());
    model->Configure(inputs, 5);
    return model;
  }

  // Plays random actions for `steps` steps; with a model, runs it online beside the batch.
  OnlinePass Play(RewardModel* model, uint64_t seed, int steps) {
    OnlinePass pass;
    env_->SetRecorder([&](EpisodeRecord&& r) { pass.records.emplace(r.id, std::move(r)); });
    env_->Reset(seed);
    if (model) model->Begin(*env_);
    auto policy = LoadedRegistry().Create<Policy>("random");
    const int P = env_->Spec().num_learning;
    std::vector<int32_t> actions(static_cast<std::size_t>(env_->Spec().num_envs) * P);
    for (int t = 0; t < steps; ++t) {
      policy->Act(*env_, false, actions);
      env_->Step(actions);
      if (!model) continue;
      model->Observe(*env_, actions);
      const auto terminal = model->TerminalRewards();
      const auto done = env_->AgentDone();
      for (std::size_t k = 0; k < terminal.size(); ++k) {
        const int e = static_cast<int>(k) / P;
        const int64_t id = env_->EpisodeDone()[e] ? env_->LastEpisode(e).id : env_->EpisodeId(e);
        if (done[k]) {
          pass.rewards[{id, static_cast<int>(k) % P}].push_back(terminal[k]);
        } else if (terminal[k] != 0.0f) {
          ++pass.misplaced;
        }
      }
    }
    env_->SetRecorder({});
    return pass;
  }

  std::vector<float> Scores(RewardModel& model, std::span<const EncodedEpisode* const> batch) {
    nn::Tape tape(nn::Tape::Mode::kInference);
    const auto v = tape.Value(model.Score(tape, batch));
    EXPECT_EQ(v.rows(), static_cast<int>(batch.size()) * env_->Spec().num_learning);
    EXPECT_EQ(v.cols(), 1);
    return std::vector<float>(v.data(), v.data() + v.size());
  }

  std::shared_ptr<Environment> env_;
  std::shared_ptr<RewardModel> model_;
  std::vector<EncodedEpisode> encoded_;
};

TEST_P(RewardModelConformance, DeclaresItsFeedbackLevel) {
  const FeedbackLevel level = model_->DefaultLevel();
  EXPECT_TRUE(level == FeedbackLevel::kAgent || level == FeedbackLevel::kTeam);
}

TEST_P(RewardModelConformance, ScoresOneFiniteRowPerAgentWhateverTheBatch) {
  ASSERT_GE(encoded_.size(), 4u);
  std::vector<const EncodedEpisode*> forward, backward;
  for (const auto& e : encoded_) forward.push_back(&e);
  backward.assign(forward.rbegin(), forward.rend());
  const int P = env_->Spec().num_learning;
  const std::vector<float> a = Scores(*model_, forward), b = Scores(*model_, backward);
  const std::size_t n = forward.size();
  for (std::size_t k = 0; k < n; ++k) {
    for (int i = 0; i < P; ++i) {
      const float x = a[k * P + i], y = b[(n - 1 - k) * P + i];
      ASSERT_TRUE(std::isfinite(x)) << "episode " << forward[k]->id << " agent " << i;
      EXPECT_NEAR(x, y, 1e-5f) << "the score of episode " << forward[k]->id << " agent " << i
                               << " depends on the other episodes of its batch";
    }
  }
  // A model that ignored its input would score every agent alike.
  EXPECT_GT(*std::max_element(a.begin(), a.end()) - *std::min_element(a.begin(), a.end()), 1e-6f);
}

TEST_P(RewardModelConformance, OnlineRewardsEqualOfflineScoresOnTheStepEachTrajectoryEnds) {
  const OnlinePass pass = Play(model_.get(), 23, 300);
  EXPECT_EQ(pass.misplaced, 0) << "rewards given where no trajectory ended";
  ASSERT_GE(pass.records.size(), 4u);
  const int P = env_->Spec().num_learning;
  std::vector<EncodedEpisode> episodes;
  for (const auto& [id, record] : pass.records) episodes.push_back(model_->Encode(record));
  std::vector<const EncodedEpisode*> batch;
  for (const auto& e : episodes) batch.push_back(&e);
  const std::vector<float> offline = Scores(*model_, batch);
  int early_deaths = 0;
  for (std::size_t k = 0; k < episodes.size(); ++k) {
    for (int i = 0; i < P; ++i) {
      const auto it = pass.rewards.find({episodes[k].id, i});
      ASSERT_NE(it, pass.rewards.end()) << "episode " << episodes[k].id << " agent " << i << " got no online reward";
      ASSERT_EQ(it->second.size(), 1u) << "episode " << episodes[k].id << " agent " << i << " got several";
      EXPECT_NEAR(it->second[0], offline[k * P + i], 1e-5f) << "episode " << episodes[k].id << " agent " << i;
      early_deaths += episodes[k].last_step[i] >= 0 && episodes[k].last_step[i] < episodes[k].length - 1;
    }
  }
  EXPECT_GT(early_deaths, 0) << "the pass should include agents that died before their episode ended";
}

TEST_P(RewardModelConformance, ASavedModelScoresTheSameAfterLoading) {
  const std::string path = ::testing::TempDir() + "/conformance_" + GetParam() + ".h5";
  model_->SetScale({0.25, 2.0});
  model_->Save(path, {{"criterion", "test"}});
  auto loaded = RewardModel::Load(path, LoadedRegistry());
  EXPECT_EQ(loaded->ComponentName(), GetParam());
  EXPECT_EQ(loaded->Inputs(), model_->Inputs());
  EXPECT_DOUBLE_EQ(loaded->Scale().std, 2.0);
  EXPECT_EQ(RewardModel::ReadAttribute(path, "criterion"), "test");
  std::vector<const EncodedEpisode*> batch;
  for (const auto& e : encoded_) batch.push_back(&e);
  EXPECT_EQ(Scores(*loaded, batch), Scores(*model_, batch));
}

TEST_P(RewardModelConformance, RefusesWhatWasNotMadeForIt) {
  RewardModelInputs other = model_->Inputs();
  other.num_learning += 1;
  other.num_agents += 1;
  auto mismatched = MakeModel(other);
  EXPECT_THROW(mismatched->Begin(*env_), ConfigError);
  const OnlinePass pass = Play(nullptr, 3, 120);
  ASSERT_FALSE(pass.records.empty());
  EXPECT_THROW(mismatched->Encode(pass.records.begin()->second), FileError);
  nn::Tape tape;
  EXPECT_THROW(model_->Score(tape, {}), ConfigError);
  auto unconfigured = LoadedRegistry().Create<RewardModel>(GetParam());
  EXPECT_THROW(unconfigured->Encode(pass.records.begin()->second), ConfigError);
  EXPECT_THROW(model_->Observe(*env_, std::vector<int32_t>(3)), ConfigError);
}

INSTANTIATE_TEST_SUITE_P(AllRewardModels, RewardModelConformance, ::testing::ValuesIn(RewardModelNames()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace prefmarl
