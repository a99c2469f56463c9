// `prefmarl check-plugin FILE.so [--json]`: loads one plugin library and runs the conformance suite
// of each component it registers (conformance.hpp), one line per component and check.
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/testing/conformance.hpp"

namespace prefmarl::cli {
namespace {

void CheckPlugin(const std::string& file, bool json) {
  // dlopen() searches the library path for a name without a slash: always give it a path.
  const std::string path = std::filesystem::absolute(file).lexically_normal().string();
  const std::vector<ComponentChecks> components = CheckPluginLibrary(path, LoadedRegistry());
  std::size_t checks = 0;
  std::vector<std::string> failed;
  for (const ComponentChecks& component : components) {
    for (const CheckResult& check : component.checks) {
      ++checks;
      if (!check.passed) failed.push_back(component.name + "/" + check.name);
    }
  }
  if (json) {
    nlohmann::ordered_json out = {{"library", path}, {"passed", failed.empty()}};
    out["components"] = nlohmann::ordered_json::array();
    for (const ComponentChecks& component : components) {
      nlohmann::ordered_json entry = {{"interface", component.interface_name}, {"name", component.name},
                                      {"passed", component.Passed()}};
      entry["checks"] = nlohmann::ordered_json::array();
      for (const CheckResult& check : component.checks) {
        entry["checks"].push_back({{"name", check.name}, {"passed", check.passed}, {"reason", check.reason}});
      }
      out["components"].push_back(std::move(entry));
    }
    std::cout << out.dump(2) << "\n";
  } else {
    for (const ComponentChecks& component : components) {
      for (const CheckResult& check : component.checks) {
        std::cout << (check.passed ? "pass  " : "FAIL  ") << component.interface_name << " " << component.name << "  "
                  << check.name << (check.passed ? "" : ": " + check.reason) << "\n";
      }
    }
    if (failed.empty()) {
      std::cout << path << ": all " << checks << " checks of " << components.size() << " component"
                << (components.size() == 1 ? "" : "s") << " passed\n";
    }
  }
  if (!failed.empty()) {
    std::string names;
    for (const std::string& name : failed) names += (names.empty() ? "" : ", ") + name;
    throw Error("check-plugin: " + std::to_string(failed.size()) + " of " + std::to_string(checks) + " checks failed in " +
                path + ": " + names);
  }
}

const CommandRegistration kCheckPlugin("check-plugin", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("check-plugin",
                                 "Load one plugin library and run the conformance suite of every component it registers");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("library", *file, "The plugin library (prefmarl_<name>.so)")->required();
  cmd->add_flag("--json", *json, "Print the results as JSON");
  cmd->footer("Exit status: 0 every check passed; 1 a check failed (named on stderr) or the library does not load; "
              "64 usage error. The other components the checks need (an environment to play, the built-in random "
              "policy) come from the usual plugin folders (prefmarl plugins).");
  cmd->callback([=] { CheckPlugin(*file, *json); });
});

}  // namespace
}  // namespace prefmarl::cli
