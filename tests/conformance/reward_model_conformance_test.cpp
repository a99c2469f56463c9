// The RewardModel conformance suite (conformance.hpp) over every registered reward model: one
// finite score per agent independent of the batch; online rewards equal offline scores on the step
// each trajectory ends; a saved model scores the same after loading; what was not made for it is
// refused. The same checks `prefmarl check-plugin` runs.
#include <gtest/gtest.h>

#include "prefmarl/testing.hpp"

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

}  // namespace
}  // namespace prefmarl
