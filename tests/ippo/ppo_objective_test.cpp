// IPPO's PPO objective (plugins/ippo/ppo_objective.hpp): the clipped surrogate's gradient through
// the NN core's checker, its values at the clip boundaries, and the objective's terms.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ppo_problem.hpp"
#include "nn/test_util.hpp"
#include "ppo_objective.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/ops.hpp"

namespace prefmarl::ippo {
namespace {

using nn::Matrix;
using nn::MatrixMap;
using nn::Parameter;
using nn::Tape;
using nn::Var;
using nn::testing::GradientsOk;
using nn::testing::Random;
using Leaves = std::span<const Var>;

TEST(PpoObjective, ClipSurrogateGradients) {
  // Ratios exp(lp - old) spread over both sides of [0.8, 1.2] and both advantage signs, away from
  // the clip boundaries where the surrogate has kinks.
  Parameter lp = Random("log_prob", 8, 1, 15, -1.0, -0.2), old = Random("old_log_prob", 8, 1, 16);
  Parameter adv = Random("advantage", 8, 1, 17, -2.0, 2.0);
  const float offsets[8] = {-0.5f, -0.1f, 0.05f, 0.4f, -0.4f, 0.1f, -0.05f, 0.5f};
  for (int i = 0; i < 8; ++i) old.value(i, 0) = lp.value(i, 0) - offsets[i];
  EXPECT_TRUE(GradientsOk(nn::CheckGradients({&lp, &old, &adv}, [](Tape&, Leaves v) {
    return PpoClipSurrogate(v[0], v[1], v[2], 0.2f);
  })));
}

TEST(PpoObjective, ClipSurrogateValues) {
  Tape t(Tape::Mode::kInference);
  Matrix lp(3, 1), old(3, 1), adv(3, 1);
  lp << std::log(1.5f), std::log(0.5f), std::log(0.5f);
  old << 0.0f, 0.0f, 0.0f;
  adv << 1.0f, 1.0f, -1.0f;
  const MatrixMap surrogate = t.Value(PpoClipSurrogate(t.Constant(lp), t.Constant(old), t.Constant(adv), 0.2f));
  EXPECT_NEAR(surrogate(0, 0), 1.2f, 1e-6);   // clipped from above
  EXPECT_NEAR(surrogate(1, 0), 0.5f, 1e-6);   // min picks the unclipped ratio
  EXPECT_NEAR(surrogate(2, 0), -0.8f, 1e-6);  // negative advantage: clipped from below
}

TEST(PpoObjective, ShapeMismatchNamesOperandAndShape) {
  Tape t;
  const Matrix column = Matrix::Zero(4, 1), short_column = Matrix::Zero(3, 1);
  try {
    PpoClipSurrogate(t.Constant(column), t.Constant(column), t.Constant(short_column), 0.2f);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "ippo::PpoClipSurrogate: advantage must be 4 x 1, got 3 x 1");
  }
}

TEST(PpoObjective, LossIsTheWeightedSumOfItsTerms) {
  prefmarl::testing::PpoProblem ppo(64);
  Tape& tape = ppo.tape;
  const PpoBatch batch{ppo.obs.data(), 64, 54, ppo.actions, ppo.old_log_probs.data(), ppo.advantages.data(),
                       ppo.returns.data()};
  const PpoTerms terms = PpoObjective(tape, ppo.actor, ppo.critic, batch, {0.2f, 0.01f, 0.5f});
  const auto value = [&](Var v) { return static_cast<double>(tape.Value(v)(0, 0)); };
  EXPECT_NEAR(value(terms.loss), -value(terms.surrogate) - 0.01 * value(terms.entropy) + 0.5 * value(terms.value_loss),
              1e-6);
  // The value loss is half the mean squared error of the critic to the returns.
  Tape check(Tape::Mode::kInference);
  const Matrix values = check.Value(ppo.critic.Forward(check, check.Constant(ppo.obs)));
  EXPECT_NEAR(value(terms.value_loss), 0.5 * (values - ppo.returns).squaredNorm() / 64.0, 1e-5);
  EXPECT_EQ(terms.log_prob.rows(), 64);
}

}  // namespace
}  // namespace prefmarl::ippo
