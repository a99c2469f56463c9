// The registry on its own: built-in components, duplicates, typed creation.
#include <gtest/gtest.h>

#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/policy.hpp"

namespace prefmarl {
namespace {

class CountingEvaluator final : public Evaluator {
 protected:
  std::vector<AgentLabel> DoEvaluate(const EpisodeRecord& e) const override {
    return std::vector<AgentLabel>(static_cast<std::size_t>(e.num_learning));
  }
};

ComponentInfo Info(const std::string& name, const std::string& source) {
  ComponentInfo info;
  info.interface_name = Evaluator::kInterfaceName;
  info.name = name;
  info.summary = "test";
  info.params = {ParamSpec::Double("threshold", 1.0, "test").Positive()};
  info.factory = [](const Params&) { return std::make_unique<CountingEvaluator>(); };
  info.source = source;
  return info;
}

TEST(Registry, RefusesDuplicateNamingBothSources) {
  Registry registry;
  registry.Add(Info("x", "libA.so"));
  try {
    registry.Add(Info("x", "libB.so"));
    FAIL() << "expected PluginError";
  } catch (const PluginError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("libA.so"), std::string::npos) << message;
    EXPECT_NE(message.find("libB.so"), std::string::npos) << message;
  }
}

TEST(Registry, SameNameInAnotherInterfaceIsFine) {
  Registry registry;
  registry.Add(Info("x", "libA.so"));
  ComponentInfo policy = Info("x", "libB.so");
  policy.interface_name = Policy::kInterfaceName;
  EXPECT_NO_THROW(registry.Add(std::move(policy)));
  EXPECT_EQ(registry.List().size(), 2u);
  EXPECT_EQ(registry.List("policy").size(), 1u);
}

// A parameter added after files were written: a file without it rebuilds the component with the
// value it was made with, a file with it keeps its own, and a fresh component takes the default.
TEST(Registry, StoredParamsGiveParametersAddedLaterTheirValueInOlderFiles) {
  Registry registry;
  ComponentInfo info = Info("x", "libA.so");
  info.params.push_back(ParamSpec::Int("window", 10, "added later").Min(0).InOlderFiles(YAML::Node(0)));
  registry.Add(std::move(info));
  const ComponentIdentity older{Evaluator::kInterfaceName, "x", YAML::Load("{threshold: 2}")};
  const auto rebuilt = CreateFromIdentity(older, registry);
  EXPECT_EQ(rebuilt->ResolvedParams().GetInt("window"), 0);
  EXPECT_EQ(rebuilt->ResolvedParams().GetDouble("threshold"), 2.0);
  const ComponentIdentity newer{Evaluator::kInterfaceName, "x", YAML::Load("{threshold: 2, window: 7}")};
  EXPECT_EQ(StoredParams(newer, registry)["window"].as<int>(), 7);
  const ComponentIdentity bare{Evaluator::kInterfaceName, "x", YAML::Node()};
  EXPECT_EQ(StoredParams(bare, registry)["window"].as<int>(), 0);
  EXPECT_EQ(registry.Create<Evaluator>("x")->ResolvedParams().GetInt("window"), 10);
}

TEST(Registry, CreateValidatesParametersAgainstTheDeclaration) {
  Registry registry;
  registry.Add(Info("x", "libA.so"));
  EXPECT_NO_THROW(registry.Create<Evaluator>("x", YAML::Load("{threshold: 2}")));
  EXPECT_THROW(registry.Create<Evaluator>("x", YAML::Load("{threshold: -2}")), ConfigError);
  EXPECT_THROW(registry.Create<Evaluator>("x", YAML::Load("{thresold: 2}")), ConfigError);
}

TEST(Registry, CreateOfTheWrongInterfaceIsAnUnknownName) {
  Registry registry;
  registry.Add(Info("x", "libA.so"));
  EXPECT_THROW(registry.Create<Policy>("x"), PluginError);
}

TEST(Registry, BuiltinRandomPolicyIsRegistered) {
  Registry registry;
  RegisterBuiltinComponents(registry);
  ASSERT_TRUE(registry.Contains("policy", "random"));
  EXPECT_EQ(registry.Find("policy", "random").source, "<built-in>");
  EXPECT_NE(registry.Create<Policy>("random"), nullptr);
}

}  // namespace
}  // namespace prefmarl
