#include <gtest/gtest.h>

#include "prefmarl/error.hpp"
#include "prefmarl/params.hpp"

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

TEST(Params, PrintsResolvedValuesInDeclarationOrder) {
  const Params p = Params::Resolve(Specs(), YAML::Node(), "test");
  const std::string text = p.ToYamlString();
  EXPECT_LT(text.find("speed"), text.find("agents"));
  EXPECT_LT(text.find("agents"), text.find("actions"));
}

}  // namespace
}  // namespace prefmarl
