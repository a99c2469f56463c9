// GAE against hand-computed values, with a termination, a truncation and a dead agent.
#include <gtest/gtest.h>

#include <vector>

#include "prefmarl/core/gae.hpp"

namespace prefmarl {
namespace {

TEST(Gae, HandComputedTerminationTruncationAndDeath) {
  // Slot 0: steps 0,1 then terminal at 1; new episode at 2 runs to the rollout end (bootstrap 2).
  // Slot 1: step 0, truncated at 1 (final observation value 4); new episode at 2, dies at 2;
  //         step 3 invalid (dead).
  const int T = 4, K = 2;
  const float g = 0.5f, l = 0.5f;
  std::vector<float> r = {1, 0, 0, 2, 3, 1, 1, 0};
  std::vector<float> v = {1, 2, 1, 1, 2, 3, 1, 0};
  std::vector<uint8_t> valid = {1, 1, 1, 1, 1, 1, 1, 0};
  std::vector<uint8_t> terminal = {0, 0, 1, 0, 0, 1, 0, 0};
  std::vector<uint8_t> truncated = {0, 0, 0, 1, 0, 0, 0, 0};
  std::vector<float> truncated_values = {0, 0, 0, 4, 0, 0, 0, 0};
  std::vector<float> bootstrap = {2, 9};
  std::vector<float> adv(T * K), ret(T * K);
  GaeInputs in{T, K, r, v, valid, terminal, truncated, truncated_values, bootstrap};
  ComputeGae(in, g, l, adv, ret);

  // Slot 0, episode 2 (t = 2, 3): d3 = 1 + .5*2 - 1 = 1; d2 = 3 + .5*1 - 2 = 1.5; A2 = 1.5 + .25*1.
  EXPECT_FLOAT_EQ(adv[3 * K + 0], 1.0f);
  EXPECT_FLOAT_EQ(adv[2 * K + 0], 1.75f);
  // Slot 0, episode 1: d1 = 0 + 0 - 1 = -1 (terminal); d0 = 1 + .5*1 - 1 = .5; A0 = .5 + .25*-1.
  EXPECT_FLOAT_EQ(adv[1 * K + 0], -1.0f);
  EXPECT_FLOAT_EQ(adv[0 * K + 0], 0.25f);
  // Slot 1: t = 3 invalid; t = 2 dies (terminal): d = r - v = 1 - 3.
  EXPECT_FLOAT_EQ(adv[3 * K + 1], 0.0f);
  EXPECT_FLOAT_EQ(adv[2 * K + 1], 1.0f - 3.0f);
  // t = 1 truncated: d = 2 + .5*4 - 1 = 3, no carry; t = 0: d = 0 + .5*1 - 2 = -1.5, A = -1.5 + .25*3.
  EXPECT_FLOAT_EQ(adv[1 * K + 1], 3.0f);
  EXPECT_FLOAT_EQ(adv[0 * K + 1], -0.75f);
  for (int i = 0; i < T * K; ++i) {
    if (valid[i]) {
      EXPECT_FLOAT_EQ(ret[i], adv[i] + v[i]) << i;
    }
  }
  EXPECT_FLOAT_EQ(ret[3 * K + 1], 0.0f);
}

TEST(Gae, LambdaOneGivesDiscountedReturnsMinusValues) {
  const int T = 3, K = 1;
  std::vector<float> r = {1, 1, 1}, v = {0.5f, 0.25f, 0.125f};
  std::vector<uint8_t> valid = {1, 1, 1}, terminal = {0, 0, 1}, truncated = {0, 0, 0};
  std::vector<float> tv = {0, 0, 0}, boot = {100};
  std::vector<float> adv(3), ret(3);
  ComputeGae({T, K, r, v, valid, terminal, truncated, tv, boot}, 0.9f, 1.0f, adv, ret);
  EXPECT_NEAR(ret[0], 1 + 0.9 + 0.81, 1e-6);
  EXPECT_NEAR(ret[1], 1 + 0.9, 1e-6);
  EXPECT_NEAR(ret[2], 1, 1e-6);
}

}  // namespace
}  // namespace prefmarl

namespace prefmarl {
namespace {

// The contract of algorithm.hpp's RewardHook: a learned terminal reward given on the step an
// agent's trajectory ends reaches that trajectory, also when the agent dies before its episode
// ends; a reward on a step the agent did not act on (after its death) is dropped.
TEST(Gae, ATerminalRewardOnTheLastValidStepReachesTheTrajectoryAndNoneAfterDeathDoes) {
  // One slot: acts on steps 0 and 1, dies on step 1 (terminal), dead on steps 2 and 3.
  const int T = 4, K = 1;
  const float g = 0.9f, l = 1.0f;
  std::vector<float> v(T, 0.0f), bootstrap = {0.0f};
  std::vector<uint8_t> valid = {1, 1, 0, 0}, terminal = {0, 1, 0, 0}, truncated(T, 0);
  std::vector<float> truncated_values(T, 0.0f), adv(T), ret(T);
  // +5 on the death step (where the hook puts it): the return of step 0 sees 0.9 x 5.
  std::vector<float> at_death = {0, 5, 0, 0};
  ComputeGae({T, K, at_death, v, valid, terminal, truncated, truncated_values, bootstrap}, g, l, adv, ret);
  EXPECT_FLOAT_EQ(ret[1], 5.0f);
  EXPECT_FLOAT_EQ(ret[0], 4.5f);
  // The same reward at the episode's end (step 3), where the dead agent has no sample, is lost.
  std::vector<float> at_episode_end = {0, 0, 0, 5};
  ComputeGae({T, K, at_episode_end, v, valid, terminal, truncated, truncated_values, bootstrap}, g, l, adv, ret);
  EXPECT_FLOAT_EQ(ret[0], 0.0f);
  EXPECT_FLOAT_EQ(ret[1], 0.0f);
  EXPECT_FLOAT_EQ(ret[3], 0.0f);
}

}  // namespace
}  // namespace prefmarl
