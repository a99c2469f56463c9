// `prefmarl plugins` and `prefmarl describe <interface> <name>`.
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/registry.hpp"

namespace prefmarl::cli {
namespace {

nlohmann::json YamlToJson(const YAML::Node& node) {
  if (node.IsSequence()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& element : node) out.push_back(YamlToJson(element));
    return out;
  }
  if (node.IsMap()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& item : node) out[item.first.as<std::string>()] = YamlToJson(item.second);
    return out;
  }
  if (!node.IsScalar()) return nullptr;
  const std::string text = node.Scalar();
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size()) {
      if (text.find_first_of(".eE") == std::string::npos) return static_cast<int64_t>(value);
      return value;
    }
  } catch (const std::exception&) {
  }
  if (text == "true") return true;
  if (text == "false") return false;
  return text;
}

std::string Flow(const YAML::Node& node) {
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

void ListPlugins(bool json) {
  Registry& registry = LoadedRegistry();
  const auto components = registry.List();
  if (json) {
    nlohmann::json out;
    out["components"] = nlohmann::json::array();
    for (const auto* info : components) {
      out["components"].push_back({{"interface", info->interface_name},
                                   {"name", info->name},
                                   {"summary", info->summary},
                                   {"library", info->source}});
    }
    out["folders"] = registry.SearchedFolders();
    out["failures"] = registry.LoadFailures();
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::string current;
  for (const auto* info : components) {
    if (info->interface_name != current) {
      current = info->interface_name;
      std::cout << current << ":\n";
    }
    std::cout << "  " << info->name << " - " << info->summary << "\n      [" << info->source << "]\n";
  }
  std::cout << "plugin folders searched:";
  for (const auto& folder : registry.SearchedFolders()) std::cout << " " << folder;
  std::cout << "\n";
  for (const auto& failure : registry.LoadFailures()) std::cout << "not loaded: " << failure << "\n";
}

// With a parameter file or overrides: validate them and print the resolved parameters only.
void PrintResolved(const ComponentInfo& info, const std::string& params_file,
                   const std::vector<std::string>& overrides, bool json) {
  YAML::Node given = params_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(params_file);
  ApplyOverrides(given, overrides);
  const std::string context = info.interface_name + " '" + info.name + "'" +
                              (params_file.empty() ? "" : " (parameters from " + params_file + ")");
  const Params resolved = Params::Resolve(info.params, given, context);
  // Creating the component runs its own cross-parameter checks too (e.g. min <= max).
  LoadedRegistry().CreateComponent(info.interface_name, info.name, given);
  if (json) {
    std::cout << YamlToJson(resolved.Yaml()).dump(2) << "\n";
  } else {
    std::cout << resolved.ToYamlString() << "\n";
  }
}

void Describe(const std::string& interface_name, const std::string& name, const std::string& params_file,
              const std::vector<std::string>& overrides, bool json) {
  const ComponentInfo& info = LoadedRegistry().Find(interface_name, name);
  if (!params_file.empty() || !overrides.empty()) {
    PrintResolved(info, params_file, overrides, json);
    return;
  }
  if (json) {
    nlohmann::json out = {{"interface", info.interface_name}, {"name", info.name},
                          {"summary", info.summary}, {"library", info.source}};
    out["parameters"] = nlohmann::json::array();
    for (const auto& p : info.params) {
      out["parameters"].push_back({{"name", p.name}, {"type", ToString(p.type)},
                                   {"default", YamlToJson(p.default_value)}, {"doc", p.doc},
                                   {"constraint", p.ConstraintText()}});
    }
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::cout << info.interface_name << " '" << info.name << "': " << info.summary << "\n";
  std::cout << "library: " << info.source << "\n";
  if (info.params.empty()) {
    std::cout << "no parameters\n";
    return;
  }
  std::cout << "parameters (name: type = default  [constraint]  doc):\n";
  for (const auto& p : info.params) {
    std::cout << "  " << p.name << ": " << ToString(p.type) << " = " << Flow(p.default_value);
    const std::string constraint = p.ConstraintText();
    if (!constraint.empty()) std::cout << "  [" << constraint << "]";
    std::cout << "\n      " << p.doc << "\n";
  }
}

const CommandRegistration kPlugins("plugins", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("plugins", "List every component by interface: name, summary, library");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([json] { ListPlugins(*json); });
});

const CommandRegistration kDescribe("describe", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("describe", "Show a component's parameters with defaults and docs");
  auto interface_name = std::make_shared<std::string>();
  auto name = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto params_file = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  cmd->add_option("interface", *interface_name, "environment, policy, evaluator, reward_model, algorithm, query_selector or teacher")
      ->required();
  cmd->add_option("name", *name, "Component name")->required();
  cmd->add_option("--params", *params_file, "YAML file of parameters to validate; prints the resolved values");
  cmd->add_option("--set", *overrides, "key=value parameter override (repeatable); prints the resolved values")
      ->check(OverrideValidator());
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([=] { Describe(*interface_name, *name, *params_file, *overrides, *json); });
});

}  // namespace
}  // namespace prefmarl::cli
