// `prefmarl check-plugin`: a built-in plugin passes (text and JSON); the deliberately wrong
// evaluators fail and name the check; a library that does not load gives the loader's one line.
#include <filesystem>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "support/process.hpp"

namespace prefmarl {
namespace {

using testing::RunCli;

// The CLI's stdout alone (stderr dropped), for --json.
testing::CommandResult RunCliStdout(const std::string& arguments) {
  return testing::RunCommand("{ '" + std::string(PREFMARL_CLI) + "' " + arguments + " 2>/dev/null; }");
}

std::string BuiltPlugin(const std::string& name) {
  return std::string(PREFMARL_BINARY_DIR) + "/plugins/prefmarl_" + name + ".so";
}

TEST(CheckPluginCli, ABuiltInPluginPassesEveryCheck) {
  const auto r = RunCli("check-plugin " + BuiltPlugin("in_circle"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pass  evaluator in_circle  valid_labels\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pass  evaluator in_circle  poor_verdicts_have_evidence\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("prefmarl_in_circle.so: all 9 checks of 1 component passed"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("FAIL"), std::string::npos) << r.output;
}

TEST(CheckPluginCli, JsonListsEveryComponentAndCheck) {
  const auto r = RunCliStdout("check-plugin --json " + BuiltPlugin("usv_pursuit"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto out = nlohmann::json::parse(r.output);
  EXPECT_TRUE(out["passed"].get<bool>());
  ASSERT_EQ(out["components"].size(), 2u);  // the environment and the heuristic policy
  EXPECT_EQ(out["components"][0]["interface"], "environment");
  EXPECT_EQ(out["components"][0]["checks"].size(), 8u);
  EXPECT_EQ(out["components"][1]["name"], "heuristic");
  for (const auto& check : out["components"][1]["checks"]) EXPECT_TRUE(check["passed"].get<bool>()) << check.dump();
}

TEST(CheckPluginCli, WrongEvaluatorsFailAndNameTheCheck) {
  const auto r = RunCli("check-plugin " + std::string(PREFMARL_WRONG_EVALUATORS));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAIL  evaluator wrong_count  valid_labels: episode 0 (3 learning agents, 3 others, 0 steps): "
                          "evaluator 'wrong_count' returned 2 labels for 3 agents"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("FAIL  evaluator evidence_past_the_end  valid_labels: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FAIL  evaluator unexplained_poor  poor_verdicts_have_evidence: episode 0, agent 0"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("pass  evaluator unexplained_poor  deterministic"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: check-plugin: 3 of 12 checks failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("12 checks failed in " + std::string(PREFMARL_WRONG_EVALUATORS) +
                          ": evidence_past_the_end/valid_labels, unexplained_poor/poor_verdicts_have_evidence, "
                          "wrong_count/valid_labels"),
            std::string::npos)
      << r.output;
  const auto json = RunCliStdout("check-plugin --json " + std::string(PREFMARL_WRONG_EVALUATORS));
  EXPECT_EQ(json.exit_code, 1);
  EXPECT_FALSE(nlohmann::json::parse(json.output)["passed"].get<bool>());
}

// A reward model whose online path reads the observation after the step: the check says where the
// online rewards first differ from the offline scores and names the convention it broke.
TEST(CheckPluginCli, AnOnlinePathOnTheCurrentObservationFailsAndSaysWhere) {
  const auto r = RunCli("check-plugin " + std::string(PREFMARL_CURRENT_OBSERVATION_REWARD));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("pass  reward_model current_observation  finite_scores_independent_of_the_batch"), std::string::npos)
      << r.output;
  const std::regex failure(
      "FAIL  reward_model current_observation  online_rewards_equal_offline_scores: online rewards differ from offline "
      "scores for [0-9]+ of [0-9]+ agents by more than [0-9.]+ \\(at most [0-9.]+\\); first at episode [0-9]+ agent [0-9], step [0-9]+ \\(its trajectory's last, where "
      "the online reward is given\\): online reward -?[0-9.]+, offline score -?[0-9.]+\\. A likely cause: the online path "
      "read env.Observations\\(\\) after the step, the current step's observation, where an agent's step t pairs its "
      "action with the observation it acted on, the previous step's \\(EpisodeRecord::Observation\\(t, p\\)\\)");
  EXPECT_TRUE(std::regex_search(r.output, failure)) << r.output;
}

// A model that scores only whole trajectories gives no running rewards: the suite checks that it
// refuses to be asked for them, and fine-tuning's potential-based delivery refuses it.
TEST(CheckPluginCli, AModelWithoutRunningRewardsRefusesThePotentialDelivery) {
  const auto r = RunCli("check-plugin " + std::string(PREFMARL_CURRENT_OBSERVATION_REWARD));
  EXPECT_NE(r.output.find("pass  reward_model current_observation  running_rewards_equal_offline_scores_of_the_steps_so_far"),
            std::string::npos)
      << r.output;
  Registry registry;
  LoadPlugin(PREFMARL_CURRENT_OBSERVATION_REWARD, registry);
  const auto model = registry.Create<RewardModel>("current_observation", YAML::Node(YAML::NodeType::Map));
  model->Configure({"usv_pursuit", 3, 6, 10, 5}, 1);
  EXPECT_FALSE(model->GivesRunningRewards());
  EXPECT_THROW(LearnedRewardHook(*model, 1.0f, RewardDelivery::kPotential), ConfigError);
  EXPECT_NO_THROW(LearnedRewardHook(*model, 1.0f, RewardDelivery::kTerminal));
}

// A model file whose reward model is not loaded: the file is named, and how to load its plugin.
TEST(CheckPluginCli, AModelFileOfARewardModelNotLoadedIsNamed) {
  Registry registry;
  LoadPlugin(PREFMARL_CURRENT_OBSERVATION_REWARD, registry);
  const auto model = registry.Create<RewardModel>("current_observation", YAML::Node(YAML::NodeType::Map));
  model->Configure({"usv_pursuit", 3, 6, 10, 5}, 1);
  const std::string path = testing::ProcessTempDir("check_plugin_unloaded") + "/reward_model.h5";
  model->Save(path, {});
  const auto r = RunCli("score-reward --model " + path + " --episodes episodes.h5 --labels labels.jsonl");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("prefmarl: error: " + path + ": unknown reward_model 'current_observation'. Available reward_model "
                           "components: ",
                           0),
            0u)
      << r.output;
  EXPECT_NE(r.output.find("; search another folder too with PREFMARL_PLUGIN_PATH=<folder>[:<folder>...]"), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

// The loader's one line, and nothing else.
void ExpectLoaderRefusal(const std::string& library, const std::string& expected, const std::string& env = "") {
  SCOPED_TRACE(library);
  const auto r = testing::RunCommand(env + " '" + std::string(PREFMARL_CLI) + "' check-plugin " + library);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output.rfind("prefmarl: error: ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(CheckPluginCli, BrokenLibrariesGiveTheLoadersMessage) {
  const std::string fixtures = PREFMARL_LOADER_FIXTURES;
  ExpectLoaderRefusal(fixtures + "/prefmarl_fixture_no_hook.so", "does not export the symbol 'prefmarl_plugin_hook'");
  ExpectLoaderRefusal(fixtures + "/prefmarl_fixture_unresolved.so",
                      "undefined symbol: prefmarl_fixture_symbol_that_does_not_exist");
  ExpectLoaderRefusal(fixtures + "/prefmarl_fixture_wrong_version.so",
                      "was built for plugin API version " + std::to_string(PREFMARL_PLUGIN_API_VERSION + 41));
  ExpectLoaderRefusal(fixtures + "/prefmarl_fixture_old_version.so",
                      "(plugin 'fixture_old_version') was built for plugin API version " +
                          std::to_string(PREFMARL_PLUGIN_API_VERSION - 1) + " but this prefmarl uses version " +
                          std::to_string(PREFMARL_PLUGIN_API_VERSION) + "; rebuild the plugin");
  ExpectLoaderRefusal(fixtures + "/no_such_plugin.so", "cannot load plugin library " + fixtures + "/no_such_plugin.so");
  // A name another loaded library has: both libraries named.
  const std::string folder = testing::ProcessTempDir("check_plugin_duplicate");
  std::filesystem::copy_file(fixtures + "/prefmarl_fixture_good.so", folder + "/prefmarl_fixture_good.so",
                             std::filesystem::copy_options::overwrite_existing);
  ExpectLoaderRefusal(fixtures + "/prefmarl_fixture_duplicate.so", "duplicate evaluator 'fixture_share'",
                      "PREFMARL_PLUGIN_PATH=" + folder);
}

TEST(CheckPluginCli, ALibraryThatCrashesWhileLoadingIsNamed) {
  const auto r = RunCli("check-plugin " + std::string(PREFMARL_CRASH_FIXTURE));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("prefmarl: crashed while loading plugin library " + std::string(PREFMARL_CRASH_FIXTURE)),
            std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace prefmarl
