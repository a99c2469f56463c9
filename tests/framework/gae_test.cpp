// GAE against hand-computed values, with a termination, a truncation and a dead agent.
#include <gtest/gtest.h>

#include <vector>

#include "prefmarl/gae.hpp"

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
    if (valid[i]) EXPECT_FLOAT_EQ(ret[i], adv[i] + v[i]) << i;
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
