// The Environment conformance suite: every registered environment must pass it (OpenSpiel's
// basic_tests in spirit). Contract checked: the declared batch parameters (EnvironmentBatch),
// honoured by CreateEnvironment; a valid static scene; buffer
// shapes; masks (a dead agent observes zeros, stays dead until its episode ends, earns nothing);
// finite outputs; episode lengths <= max_steps; reset by seed is deterministic and does not depend
// on the batch size or the thread count; records agree with what the agents saw; replaying a
// state reproduces the game; bad actions are refused.
#include <algorithm>
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "prefmarl/environment.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/policy.hpp"

namespace prefmarl {
namespace {

std::vector<std::string> EnvironmentNames() {
  std::vector<std::string> names;
  for (const auto* info : LoadedRegistry().List("environment")) names.push_back(info->name);
  return names;
}

class EnvironmentConformance : public ::testing::TestWithParam<std::string> {
 protected:
  std::shared_ptr<Environment> Make(int num_envs, int threads) const {
    return CreateEnvironment(LoadedRegistry(), GetParam(), YAML::Node(), {num_envs, threads});
  }
  // Plays `steps` steps with the random policy; returns the finished records by episode id.
  static std::map<int64_t, EpisodeRecord> Play(Environment& env, uint64_t seed, int steps) {
    std::map<int64_t, EpisodeRecord> records;
    env.SetRecorder([&](EpisodeRecord&& r) { records.emplace(r.id, std::move(r)); });
    env.Reset(seed);
    auto policy = LoadedRegistry().Create<Policy>("random");
    std::vector<int32_t> actions(static_cast<std::size_t>(env.Spec().num_envs) * env.Spec().num_learning);
    for (int t = 0; t < steps; ++t) {
      policy->Act(env, false, actions);
      env.Step(actions);
    }
    env.SetRecorder({});
    return records;
  }
};

TEST_P(EnvironmentConformance, DeclaresAndHonoursTheBatchParameters) {
  const ComponentInfo& info = LoadedRegistry().Find("environment", GetParam());
  for (const ParamSpec& batch : EnvironmentBatch::Specs()) {
    const bool declared = std::any_of(info.params.begin(), info.params.end(),
                                      [&](const ParamSpec& p) { return p.name == batch.name && p.type == batch.type; });
    EXPECT_TRUE(declared) << "every environment declares the batch parameter " << batch.name
                          << " (append EnvironmentBatch::Specs() to its own)";
  }
  const auto env = Make(3, 2);
  EXPECT_EQ(env->Spec().num_envs, 3);
  const EnvironmentBatch batch = EnvironmentBatch::FromParams(env->ResolvedParams());
  EXPECT_EQ(batch.num_envs, 3);
  EXPECT_EQ(batch.num_threads, 2);
  EXPECT_THROW(Make(0, 1), ConfigError);
}

TEST_P(EnvironmentConformance, DrawsAValidSceneThatDoesNotDependOnTheBatch) {
  const Scene one = Make(1, 1)->StaticScene();  // validated by StaticScene()
  const Scene many = Make(4, 2)->StaticScene();
  ASSERT_EQ(one.size(), many.size());
  for (std::size_t k = 0; k < one.size(); ++k) EXPECT_EQ(one[k].ToJson(), many[k].ToJson());
}

TEST_P(EnvironmentConformance, BuffersHaveTheSpecShapes) {
  auto env = Make(3, 1);
  const auto& s = env->Spec();
  EXPECT_EQ(s.num_envs, 3);
  ASSERT_GT(s.num_learning, 0);
  ASSERT_GE(s.num_agents, s.num_learning);
  ASSERT_GT(s.obs_size, 0);
  ASSERT_GT(s.num_actions, 0);
  ASSERT_GT(s.max_steps, 0);
  const std::size_t agents = static_cast<std::size_t>(s.num_envs) * s.num_learning;
  env->Reset(1);
  EXPECT_EQ(env->Observations().size(), agents * s.obs_size);
  EXPECT_EQ(env->FinalObservations().size(), agents * s.obs_size);
  EXPECT_EQ(env->Rewards().size(), agents);
  EXPECT_EQ(env->Alive().size(), agents);
  EXPECT_EQ(env->AgentDone().size(), agents);
  EXPECT_EQ(env->EpisodeDone().size(), static_cast<std::size_t>(s.num_envs));
  EXPECT_EQ(env->Truncated().size(), static_cast<std::size_t>(s.num_envs));
  for (int e = 0; e < s.num_envs; ++e) EXPECT_EQ(env->State(e).NumAgents(), s.num_agents);
}

TEST_P(EnvironmentConformance, MasksRewardsAndLengthsFollowTheContract) {
  auto env = Make(4, 2);
  const auto& s = env->Spec();
  auto policy = LoadedRegistry().Create<Policy>("random");
  std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning);
  env->Reset(3);
  int episodes = 0;
  for (int t = 0; t < 3 * s.max_steps && episodes < 12; ++t) {
    const std::vector<uint8_t> alive_before(env->Alive().begin(), env->Alive().end());
    policy->Act(*env, false, actions);
    env->Step(actions);
    for (int e = 0; e < s.num_envs; ++e) {
      const bool ended = env->EpisodeDone()[e] != 0;
      if (ended) {
        ++episodes;
        EXPECT_LE(env->LastEpisode(e).length, s.max_steps);
        EXPECT_GE(env->LastEpisode(e).length, 1);
        EXPECT_EQ(env->Truncated()[e] != 0, env->LastEpisode(e).outcome == Outcome::kTimeout &&
                                               env->LastEpisode(e).length == s.max_steps);
      } else {
        EXPECT_LT(env->EpisodeStep(e), s.max_steps);
      }
      for (int i = 0; i < s.num_learning; ++i) {
        const std::size_t k = static_cast<std::size_t>(e) * s.num_learning + i;
        ASSERT_TRUE(std::isfinite(env->Rewards()[k]));
        if (!alive_before[k]) {
          EXPECT_EQ(env->Rewards()[k], 0.0f) << "a terminated agent earned a reward";
          EXPECT_EQ(env->AgentDone()[k], 0) << "a terminated agent ended again";
          if (!ended) {
            EXPECT_EQ(env->Alive()[k], 0) << "a terminated agent came back within its episode";
          }
        } else {
          EXPECT_EQ(env->AgentDone()[k] != 0, ended || !env->Alive()[k]);
        }
        const float* o = env->Observations().data() + k * s.obs_size;
        for (int j = 0; j < s.obs_size; ++j) {
          ASSERT_TRUE(std::isfinite(o[j]));
          if (!env->Alive()[k]) {
            ASSERT_EQ(o[j], 0.0f) << "a dead agent observes something";
          }
        }
      }
    }
  }
  EXPECT_GE(episodes, 4);
}

TEST_P(EnvironmentConformance, EpisodesDependOnlyOnTheSeedNotOnBatchOrThreads) {
  auto one = Make(1, 1);
  auto many = Make(3, 2);
  const auto a = Play(*one, 42, 2 * one->Spec().max_steps);
  const auto b = Play(*many, 42, 2 * one->Spec().max_steps);
  int compared = 0;
  for (const auto& [id, record] : a) {
    const auto it = b.find(id);
    if (it == b.end()) continue;
    const EpisodeRecord& other = it->second;
    ++compared;
    EXPECT_EQ(record.seed, other.seed);
    EXPECT_EQ(record.length, other.length);
    EXPECT_EQ(record.outcome, other.outcome);
    EXPECT_EQ(record.x, other.x);
    EXPECT_EQ(record.theta, other.theta);
    EXPECT_EQ(record.action, other.action);
    EXPECT_EQ(record.reward, other.reward);
    EXPECT_EQ(record.observation, other.observation);
  }
  EXPECT_GE(compared, 1);
  // The same seed again gives the same episodes; another seed gives others.
  const auto again = Play(*one, 42, 2 * one->Spec().max_steps);
  ASSERT_EQ(again.size(), a.size());
  EXPECT_EQ(again.begin()->second.x, a.begin()->second.x);
  const auto other_seed = Play(*one, 43, one->Spec().max_steps);
  if (!other_seed.empty()) {
    EXPECT_NE(other_seed.begin()->second.x, a.begin()->second.x);
  }
}

TEST_P(EnvironmentConformance, RecordsAgreeWithWhatAgentsSaw) {
  auto env = Make(2, 1);
  const auto& s = env->Spec();
  std::vector<EpisodeRecord> records;
  env->SetRecorder([&](EpisodeRecord&& r) { records.push_back(std::move(r)); });
  env->Reset(9);
  auto policy = LoadedRegistry().Create<Policy>("random");
  std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning);
  // Game 0's observations, actions and rewards as the caller saw them, per step of its episode.
  std::vector<float> seen_obs, seen_reward;
  std::vector<int32_t> seen_action;
  while (records.empty() || records.front().id != 0) {
    ASSERT_LT(seen_reward.size(), static_cast<std::size_t>(s.max_steps + 1) * s.num_learning);
    policy->Act(*env, false, actions);
    const bool first_episode = env->EpisodeId(0) == 0;
    if (first_episode) {
      seen_obs.insert(seen_obs.end(), env->Observations().begin(), env->Observations().begin() + s.num_learning * s.obs_size);
      seen_action.insert(seen_action.end(), actions.begin(), actions.begin() + s.num_learning);
    }
    env->Step(actions);
    if (first_episode) seen_reward.insert(seen_reward.end(), env->Rewards().begin(), env->Rewards().begin() + s.num_learning);
    records.erase(std::remove_if(records.begin(), records.end(), [](const EpisodeRecord& r) { return r.id != 0; }),
                  records.end());
  }
  const EpisodeRecord& r = records.front();
  r.Validate("conformance");
  EXPECT_EQ(r.environment, GetParam());
  EXPECT_EQ(r.num_learning, s.num_learning);
  EXPECT_EQ(r.num_agents, s.num_agents);
  EXPECT_EQ(r.observation, seen_obs);
  EXPECT_EQ(r.reward, seen_reward);
  for (std::size_t k = 0; k < seen_action.size(); ++k) {
    const int expected = r.alive[r.StateIndex(static_cast<int>(k / s.num_learning), static_cast<int>(k % s.num_learning))]
                             ? seen_action[k]
                             : -1;
    EXPECT_EQ(r.action[k], expected) << "step row " << k / s.num_learning;
  }
}

TEST_P(EnvironmentConformance, ResetFromStateReproducesTheGame) {
  auto a = Make(1, 1);
  auto b = Make(1, 1);
  a->Reset(5);
  std::vector<int32_t> actions(a->Spec().num_learning, 0);
  for (int t = 0; t < 3; ++t) a->Step(actions);
  b->ResetFromState(0, a->State(0), 0, 0);
  const auto& s = a->Spec();
  for (int t = 0; t < 5 && !a->EpisodeDone()[0]; ++t) {
    ASSERT_EQ(std::vector<float>(a->Observations().begin(), a->Observations().end()),
              std::vector<float>(b->Observations().begin(), b->Observations().end()))
        << "step " << t;
    for (int i = 0; i < s.num_learning; ++i) actions[i] = (t + i) % s.num_actions;
    a->Step(actions);
    b->Step(actions);
    ASSERT_EQ(std::vector<float>(a->Rewards().begin(), a->Rewards().end()),
              std::vector<float>(b->Rewards().begin(), b->Rewards().end()));
  }
}

TEST_P(EnvironmentConformance, BadActionsAreRefused) {
  auto env = Make(2, 1);
  const auto& s = env->Spec();
  env->Reset(1);
  std::vector<int32_t> too_few(static_cast<std::size_t>(s.num_learning), 0);
  EXPECT_THROW(env->Step(too_few), ConfigError);
  std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning, 0);
  actions[0] = s.num_actions;  // agent 0 of game 0 is alive after a reset
  ASSERT_EQ(env->Alive()[0], 1);
  EXPECT_THROW(env->Step(actions), ConfigError);
}

INSTANTIATE_TEST_SUITE_P(AllEnvironments, EnvironmentConformance, ::testing::ValuesIn(EnvironmentNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(EnvironmentConformance);

}  // namespace
}  // namespace prefmarl
