#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/optim.hpp"

namespace prefmarl::nn {
namespace {

Parameter Make(std::initializer_list<float> values) {
  Parameter p;
  p.Resize(1, static_cast<int>(values.size()));
  int i = 0;
  for (float v : values) p.value(0, i++) = v;
  return p;
}

TEST(Adam, MatchesHandWorkedTwoSteps) {
  // lr 0.1, betas (0.9, 0.999), eps 1e-8; p = (1, -2).
  // Step 1, g = (0.5, -1): m = (0.05, -0.1), v = (2.5e-4, 1e-3); m_hat = g, v_hat = g^2, so each
  //   coordinate moves by lr * sign(g): p = (0.9, -1.9).
  // Step 2, g = (0.25, 1): m = 0.9 m + 0.1 g = (0.07, 0.01), v = 0.999 v + 0.001 g^2
  //   = (3.1225e-4, 1.999e-3); m_hat = m / 0.19, v_hat = v / 0.001999;
  //   p -= 0.1 * m_hat / sqrt(v_hat) = (0.0932180, 0.0052632): p = (0.8067820, -1.9052632).
  Parameter p = Make({1.0f, -2.0f});
  Parameter q = Make({3.0f});  // a second group with its own learning rate
  Adam adam({.beta1 = 0.9f, .beta2 = 0.999f, .epsilon = 1e-8f});
  std::vector<Parameter*> group0{&p}, group1{&q};
  adam.AddGroup(group0, 0.1f);
  adam.AddGroup(group1, 0.01f);
  p.grad << 0.5f, -1.0f;
  q.grad << 2.0f;
  adam.Step();
  EXPECT_NEAR(p.value(0, 0), 0.9f, 1e-6f);
  EXPECT_NEAR(p.value(0, 1), -1.9f, 1e-6f);
  EXPECT_NEAR(q.value(0, 0), 2.99f, 1e-6f);
  p.grad << 0.25f, 1.0f;
  adam.Step();
  EXPECT_NEAR(p.value(0, 0), 0.8067820f, 1e-6f);
  EXPECT_NEAR(p.value(0, 1), -1.9052632f, 1e-6f);
  EXPECT_EQ(adam.Steps(), 2);
  adam.ZeroGrad();
  EXPECT_TRUE(p.grad.isZero());
  EXPECT_TRUE(q.grad.isZero());
}

TEST(Adam, RejectsInvalidOptionsNamingTheField) {
  try {
    Adam adam({.beta1 = 1.0f});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("beta1 = 1.000000 must be in [0, 1)"), std::string::npos) << e.what();
  }
  Adam adam;
  Parameter p = Make({1.0f});
  std::vector<Parameter*> group{&p};
  EXPECT_THROW(adam.AddGroup(group, 0.0f), ConfigError);
}

TEST(ClipGradNorm, ScalesToTheMaximumNormAndReturnsTheOriginal) {
  Parameter a = Make({3.0f, 0.0f}), b = Make({4.0f});
  a.grad << 3.0f, 0.0f;
  b.grad << 4.0f;
  std::vector<Parameter*> all{&a, &b};
  EXPECT_NEAR(ClipGradNorm(all, 1.0f), 5.0f, 1e-6f);
  EXPECT_NEAR(a.grad(0, 0), 0.6f, 1e-5f);
  EXPECT_NEAR(b.grad(0, 0), 0.8f, 1e-5f);
  // Below the maximum nothing changes.
  EXPECT_NEAR(ClipGradNorm(all, 10.0f), 1.0f, 1e-5f);
  EXPECT_NEAR(b.grad(0, 0), 0.8f, 1e-5f);
  // The optimizer's form clips over all its groups together.
  Adam adam;
  std::vector<Parameter*> group_a{&a}, group_b{&b};
  adam.AddGroup(group_a, 0.1f);
  adam.AddGroup(group_b, 0.2f);
  EXPECT_NEAR(adam.ClipGradNorm(0.5f), 1.0f, 1e-5f);
  EXPECT_NEAR(a.grad(0, 0), 0.3f, 1e-5f);
  EXPECT_NEAR(b.grad(0, 0), 0.4f, 1e-5f);
}

}  // namespace
}  // namespace prefmarl::nn
