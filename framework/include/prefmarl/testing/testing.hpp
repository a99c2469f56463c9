// The plugin author's test kit: GoogleTest helpers over the framework, header-only so that the
// framework's libraries never link GoogleTest. A plugin's test includes this one header, links
// prefmarl::testing and GTest::gtest_main (what `prefmarl new-plugin` writes):
//
//   TEST(MyRule, PassesTheConformanceSuite) {
//     prefmarl::testing::LoadPlugin(PLUGIN_LIBRARY);   // the path of build/plugins/prefmarl_my_rule.so
//     EXPECT_TRUE(prefmarl::testing::PassesConformance("evaluator", "my_rule"));
//   }
//   TEST(MyRule, ...) {
//     const auto episode = prefmarl::testing::EpisodeBuilder(3, 2, 10).Kill(0, 4).Record();
//     const auto labels = prefmarl::testing::Create<prefmarl::Evaluator>("my_rule")->Evaluate(episode);
//   }
//
// Everything goes through LoadedRegistry() (plugin_loader.hpp): the built-in components and the
// plugins of the usual folders (an environment to check a policy or a reward model on) plus the
// libraries loaded here.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "prefmarl/testing/conformance.hpp"
#include "prefmarl/testing/episode_builder.hpp"

namespace prefmarl::testing {

// Loads the plugin library at `path` into LoadedRegistry() (once; a no-op after) and returns the
// registry. Throws PluginError with the loader's message when it does not load.
inline Registry& LoadPlugin(const std::string& path) {
  Registry& registry = LoadedRegistry();
  prefmarl::LoadPlugin(path, registry);
  return registry;
}

// Creates component `name` of `Interface` from parameters given as YAML text ("{key: value}").
template <typename Interface>
std::shared_ptr<Interface> Create(const std::string& name, const std::string& params_yaml = "{}") {
  return LoadedRegistry().Create<Interface>(name, YAML::Load(params_yaml));
}

// The names of every component of `interface_name` in LoadedRegistry(), e.g. to run a suite over
// each with INSTANTIATE_TEST_SUITE_P.
inline std::vector<std::string> ComponentNames(const std::string& interface_name) {
  std::vector<std::string> names;
  for (const ComponentInfo* info : LoadedRegistry().List(interface_name)) names.push_back(info->name);
  return names;
}

// Success when every check passed; else a failure listing each failed check and its reason.
inline ::testing::AssertionResult AllChecksPass(const ComponentChecks& component) {
  ::testing::AssertionResult result = ::testing::AssertionSuccess();
  bool failed = false;
  for (const CheckResult& check : component.checks) {
    if (check.passed) continue;
    if (!failed) result = ::testing::AssertionFailure() << component.interface_name << " '" << component.name << "' fails";
    failed = true;
    result << "\n  " << check.name << ": " << check.reason;
  }
  return result;
}

// The conformance suite of component `name` of interface `interface_name` ("evaluator",
// "reward_model", "query_selector", ...) in LoadedRegistry(), as the checks of `prefmarl check-plugin`.
inline ::testing::AssertionResult PassesConformance(const std::string& interface_name, const std::string& name,
                                                    const ConformanceOptions& options = {}) {
  const Registry& registry = LoadedRegistry();
  return AllChecksPass(CheckComponent(registry, registry.Find(interface_name, name), options));
}

// The named check's result among `component`'s checks: failed with `reason_part` in its reason.
// For tests of deliberately broken components.
inline ::testing::AssertionResult FailsCheck(const ComponentChecks& component, const std::string& check_name,
                                             const std::string& reason_part = "") {
  for (const CheckResult& check : component.checks) {
    if (check.name != check_name) continue;
    if (check.passed) return ::testing::AssertionFailure() << check_name << " passed";
    if (check.reason.find(reason_part) == std::string::npos) {
      return ::testing::AssertionFailure() << check_name << " failed for another reason: " << check.reason;
    }
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no check named " << check_name << " ran";
}

}  // namespace prefmarl::testing
