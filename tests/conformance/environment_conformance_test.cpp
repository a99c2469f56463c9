// The Environment, Policy and Algorithm conformance suites (conformance.hpp) over every registered
// component of those interfaces: the same checks `prefmarl check-plugin` runs.
#include <gtest/gtest.h>

#include "prefmarl/testing/testing.hpp"

namespace prefmarl {
namespace {

std::vector<std::string> Names(const std::string& interface_name) {
  std::vector<std::string> names;
  for (const auto* info : LoadedRegistry().List(interface_name)) names.push_back(info->name);
  return names;
}

class EnvironmentConformance : public ::testing::TestWithParam<std::string> {};
class PolicyConformance : public ::testing::TestWithParam<std::string> {};
class AlgorithmConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(EnvironmentConformance, PassesTheSuite) { EXPECT_TRUE(testing::PassesConformance("environment", GetParam())); }
TEST_P(PolicyConformance, PassesTheSuite) { EXPECT_TRUE(testing::PassesConformance("policy", GetParam())); }
TEST_P(AlgorithmConformance, PassesTheSuite) { EXPECT_TRUE(testing::PassesConformance("algorithm", GetParam())); }

const auto kParamName = [](const ::testing::TestParamInfo<std::string>& info) { return info.param; };
INSTANTIATE_TEST_SUITE_P(AllEnvironments, EnvironmentConformance, ::testing::ValuesIn(Names("environment")), kParamName);
INSTANTIATE_TEST_SUITE_P(AllPolicies, PolicyConformance, ::testing::ValuesIn(Names("policy")), kParamName);
INSTANTIATE_TEST_SUITE_P(AllAlgorithms, AlgorithmConformance, ::testing::ValuesIn(Names("algorithm")), kParamName);

TEST(EnvironmentSuite, RunsEveryCheckOfTheContract) {
  const auto checks = CheckEnvironment(LoadedRegistry(), "usv_pursuit");
  std::vector<std::string> names;
  for (const auto& c : checks) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"declares_batch_parameters", "scene_independent_of_batch", "buffer_shapes",
                                             "masks_rewards_and_lengths", "depends_only_on_seed",
                                             "records_agree_with_what_agents_saw", "reset_from_state_reproduces_the_game",
                                             "refuses_bad_actions"}));
}

TEST(PolicySuite, WithoutAnEnvironmentItSaysWhatIsMissing) {
  Registry empty;
  RegisterBuiltinComponents(empty);
  const ComponentChecks random = CheckComponent(empty, empty.Find("policy", "random"));
  EXPECT_TRUE(testing::FailsCheck(random, "environment_available", "none is registered"));
}

TEST(ConformanceOptions, AnUnknownEnvironmentIsNamed) {
  ConformanceOptions options;
  options.environment = "no_such_game";
  std::string error;
  EXPECT_FALSE(options.IsValid(LoadedRegistry(), &error));
  EXPECT_NE(error.find("ConformanceOptions::environment 'no_such_game' is not a registered environment (registered: "),
            std::string::npos)
      << error;
  const ComponentChecks checked = CheckComponent(LoadedRegistry(), LoadedRegistry().Find("policy", "random"), options);
  EXPECT_TRUE(testing::FailsCheck(checked, "suite_setup", "'no_such_game'"));
  options.environment = "usv_pursuit";
  EXPECT_TRUE(options.IsValid(LoadedRegistry(), &error));
}

}  // namespace
}  // namespace prefmarl
