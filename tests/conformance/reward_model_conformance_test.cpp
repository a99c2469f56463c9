// The RewardModel conformance suite (conformance.hpp) over every registered reward model: one
// finite score per agent independent of the batch; online rewards equal offline scores on the step
// each trajectory ends; a saved model scores the same after loading; what was not made for it is
// refused. The same checks `prefmarl check-plugin` runs.
#include <gtest/gtest.h>

#include "prefmarl/nn/bf16.hpp"
#include "prefmarl/testing/testing.hpp"

namespace prefmarl {
namespace {

std::vector<std::string> RewardModelNames() {
  std::vector<std::string> names;
  for (const auto* info : LoadedRegistry().List("reward_model")) names.push_back(info->name);
  return names;
}

class RewardModelConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(RewardModelConformance, PassesTheSuite) { EXPECT_TRUE(testing::PassesConformance("reward_model", GetParam())); }

INSTANTIATE_TEST_SUITE_P(AllRewardModels, RewardModelConformance, ::testing::ValuesIn(RewardModelNames()),
                         [](const auto& info) { return info.param; });

// gnn_gru's other feature sets pass the suite too (world-frame positions, no index one-hots, one
// message layer, no trail features; and a trail of one state): their online steps must give the
// offline scores as well.
TEST(RewardModelConformanceWithParameters, GnnGruWithOtherFeatures) {
  ComponentChecks checks{"reward_model", "gnn_gru", "", {}};
  checks.checks = CheckRewardModel(LoadedRegistry(), "gnn_gru", "usv_pursuit",
                                   YAML::Load("{polar_features: false, index_features: false, message_layers: 1, "
                                              "trail_steps: 0, max_readout: false}"));
  EXPECT_TRUE(testing::AllChecksPass(checks));
  ComponentChecks short_trail{"reward_model", "gnn_gru", "", {}};
  short_trail.checks = CheckRewardModel(LoadedRegistry(), "gnn_gru", "usv_pursuit", YAML::Load("{trail_steps: 1}"));
  EXPECT_TRUE(testing::AllChecksPass(short_trail));
}

// online_precision bf16: the online rewards of an untrained model stay within the tolerance
// docs/reward_models.md gives of the float32 offline scores (largest difference measured there,
// with margin), and the suite at float32's tolerance fails: the online pass did change precision.
TEST(RewardModelConformanceWithParameters, GnnGruBf16OnlinePassIsWithinItsTolerance) {
  if (!nn::Bf16ProductsSupported()) GTEST_SKIP() << "this CPU has no AVX-512 BF16: online_precision bf16 runs float32";
  constexpr float kBf16OnlineTolerance = 2e-2f;
  const YAML::Node bf16 = YAML::Load("{online_precision: bf16}");
  ComponentChecks within{"reward_model", "gnn_gru", "", {}};
  within.checks = CheckRewardModel(LoadedRegistry(), "gnn_gru", "usv_pursuit", bf16, kBf16OnlineTolerance);
  EXPECT_TRUE(testing::AllChecksPass(within));
  bool online_check_failed = false;
  for (const CheckResult& check : CheckRewardModel(LoadedRegistry(), "gnn_gru", "usv_pursuit", bf16)) {
    if (check.name == "online_rewards_equal_offline_scores") online_check_failed = !check.passed;
  }
  EXPECT_TRUE(online_check_failed);
}

}  // namespace
}  // namespace prefmarl
