#include <gtest/gtest.h>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl {
namespace {

ParamSpecs Specs() {
  return {ParamSpec::Double("speed", 12.5, "m/s").Positive(),
          ParamSpec::Int("agents", 5, "count").Min(1),
          ParamSpec::Bool("attack", false, "flag"),
          ParamSpec::String("mode", "rush", "behaviour").Choices({"rush", "idle"}),
          ParamSpec::DoubleList("actions", {-0.1, 0.0, 0.1}, "rad")};
}

TEST(Params, FillsDefaults) {
  const Params p = Params::Resolve(Specs(), YAML::Node(), "test");
  EXPECT_DOUBLE_EQ(p.GetDouble("speed"), 12.5);
  EXPECT_EQ(p.GetInt("agents"), 5);
  EXPECT_FALSE(p.GetBool("attack"));
  EXPECT_EQ(p.GetString("mode"), "rush");
  EXPECT_EQ(p.GetDoubles("actions").size(), 3u);
}

TEST(Params, OverridesGivenKeys) {
  const Params p = Params::Resolve(Specs(), YAML::Load("{speed: 3, attack: true, mode: idle}"), "test");
  EXPECT_DOUBLE_EQ(p.GetDouble("speed"), 3.0);
  EXPECT_TRUE(p.GetBool("attack"));
  EXPECT_EQ(p.GetString("mode"), "idle");
}

std::string ErrorOf(const std::string& yaml) {
  try {
    Params::Resolve(Specs(), YAML::Load(yaml), "environment 'x'");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, RejectsUnknownKeyNamingValidOnes) {
  const std::string message = ErrorOf("{sped: 3}");
  EXPECT_NE(message.find("unknown parameter 'sped'"), std::string::npos) << message;
  EXPECT_NE(message.find("speed, agents, attack, mode, actions"), std::string::npos) << message;
  EXPECT_NE(message.find("environment 'x'"), std::string::npos) << message;
}

TEST(Params, RejectsWrongTypeNamingKeyTypeAndValue) {
  const std::string message = ErrorOf("{agents: 2.5}");
  EXPECT_NE(message.find("'agents' expects int, got 2.5"), std::string::npos) << message;
  EXPECT_NE(ErrorOf("{attack: maybe}").find("expects bool"), std::string::npos);
  EXPECT_NE(ErrorOf("{actions: 3}").find("expects list<double>"), std::string::npos);
}

TEST(Params, RejectsOutOfRange) {
  EXPECT_NE(ErrorOf("{speed: -1}").find("'speed' must be > 0, got -1"), std::string::npos);
  EXPECT_NE(ErrorOf("{speed: 0}").find("must be > 0"), std::string::npos);
  EXPECT_NE(ErrorOf("{agents: 0}").find("'agents' must be >= 1"), std::string::npos);
  EXPECT_NE(ErrorOf("{mode: fly}").find("one of rush, idle"), std::string::npos);
}

TEST(Params, ReportsLineOfOffendingValue) {
  const std::string message = ErrorOf("speed: 1\nagents: x\n");
  EXPECT_NE(message.find("line 2"), std::string::npos) << message;
}

TEST(Params, AnUnknownKeyNamesTheNearestValidOne) {
  EXPECT_EQ(ErrorOf("speed: 1\nagnets: 2\n"),
            "environment 'x': unknown parameter 'agnets' (line 2; did you mean 'agents'?); valid parameters: speed, "
            "agents, attack, mode, actions");
  // Nothing near: no guess.
  EXPECT_EQ(ErrorOf("{colour: red}").find("did you mean"), std::string::npos);
}

TEST(Params, NearestNameTakesTyposOnly) {
  const std::vector<std::string> keys = {"name", "seed", "total_env_steps", "checkpoint_interval"};
  EXPECT_EQ(NearestName("total_env_step", keys), "total_env_steps");
  EXPECT_EQ(NearestName("sede", keys), "seed");  // two letters swapped
  EXPECT_EQ(NearestName("checkpoint_intervals", keys), "checkpoint_interval");
  EXPECT_EQ(NearestName("lambda", keys), "");
  EXPECT_EQ(NearestName("seed", keys), "");  // a name is no typo of itself
  EXPECT_EQ(NearestName("x", {"y"}), "");     // too short to tell
}

// A key or value that an override gave is named by the override, never by a line of the file
// (yaml-cpp reports line -1 for a node it did not read from text).
TEST(Params, AnErrorInAnOverrideNamesTheOverride) {
  YAML::Node config = YAML::Load("dataset: {episodes: 10}\nreward: {}\n");
  ApplyOverrides(config, {"datset.episodes=3", "reward.noise=-1"});
  try {
    CheckKeys(config, {"dataset", "reward"}, "tiny.yaml");
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "tiny.yaml: unknown key 'datset' (--set 'datset.episodes=3'; did you mean "
                                     "'dataset'?); valid keys: dataset, reward");
  }
  try {
    Params::Resolve({ParamSpec::Double("noise", 0.0, "share").NonNegative()}, config["reward"], "tiny.yaml: 'reward'");
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "tiny.yaml: 'reward': parameter 'noise' must be >= 0, got -1 (--set 'reward.noise=-1')");
  }
  // What the file gave keeps its line.
  EXPECT_EQ(Origin(config["dataset"]["episodes"]), "line 1");
  EXPECT_EQ(Origin(config["datset"]["episodes"]), "--set 'datset.episodes=3'");
  EXPECT_EQ(Origin(YAML::Node(3)), "");
}

TEST(Params, AMalformedOverrideIsNamedWithWhatIsWrong) {
  EXPECT_EQ(OverrideProblem("seed"), "expected key=value (give 'seed' a value: seed=<value>)");
  EXPECT_EQ(OverrideProblem("=2"), "expected key=value (the key is empty)");
  EXPECT_EQ(OverrideProblem("a..b=2"), "empty key in 'a..b'");
  EXPECT_NE(OverrideProblem("tags=[a, b").find("not valid YAML at line 1"), std::string::npos);
  EXPECT_EQ(OverrideProblem("a.b=[1, 2]"), "");
}

TEST(Params, PrintsResolvedValuesInDeclarationOrder) {
  const Params p = Params::Resolve(Specs(), YAML::Node(), "test");
  const std::string text = p.ToYamlString();
  EXPECT_LT(text.find("speed"), text.find("agents"));
  EXPECT_LT(text.find("agents"), text.find("actions"));
}

}  // namespace
}  // namespace prefmarl
