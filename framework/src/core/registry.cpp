#include "prefmarl/core/registry.hpp"

#include <algorithm>

#include "prefmarl/core/plugin_loader.hpp"

namespace prefmarl {

Component::~Component() = default;

const std::vector<std::string>& InterfaceNames() {
  static const std::vector<std::string> names = {"algorithm", "environment", "evaluator", "policy", "query_selector",
                                                 "reward_model", "teacher"};
  return names;
}

Registry& Registry::Global() {
  static Registry registry;
  return registry;
}

void Registry::Add(ComponentInfo info) {
  CheckNew(info);
  auto key = std::make_pair(info.interface_name, info.name);
  entries_.emplace(std::move(key), std::move(info));
}

void Registry::CheckNew(const ComponentInfo& info) const {
  const auto it = entries_.find({info.interface_name, info.name});
  if (it != entries_.end()) {
    throw PluginError("duplicate " + info.interface_name + " '" + info.name + "': registered by " +
                      it->second.source + " and again by " + info.source +
                      "; rename one of them or remove one library from the plugin path");
  }
}

bool Registry::Contains(const std::string& interface_name, const std::string& name) const {
  return entries_.count({interface_name, name}) != 0;
}

const ComponentInfo& Registry::Find(const std::string& interface_name, const std::string& name) const {
  const auto contested = contested_.find({interface_name, name});
  if (contested != contested_.end()) throw PluginError(contested->second);
  const auto it = entries_.find({interface_name, name});
  if (it != entries_.end()) return it->second;
  const auto& interfaces = InterfaceNames();
  if (std::find(interfaces.begin(), interfaces.end(), interface_name) == interfaces.end()) {
    std::string list;
    for (const auto& i : interfaces) list += (list.empty() ? "" : ", ") + i;
    throw PluginError("unknown interface '" + interface_name + "'; interfaces: " + list);
  }
  std::string available;
  for (const auto* info : List(interface_name)) available += (available.empty() ? "" : ", ") + info->name;
  std::string message = "unknown " + interface_name + " '" + name + "'. Available " + interface_name +
                        " components: " + (available.empty() ? "(none)" : available) + ". Plugin folders searched: ";
  std::string folders;
  for (const auto& f : searched_folders_) folders += (folders.empty() ? "" : ", ") + f;
  message += folders.empty() ? "(none; no plugins were loaded)" : folders;
  message += "; search another folder too with PREFMARL_PLUGIN_PATH=<folder>[:<folder>...]";
  for (const auto& failure : load_failures_) message += ". Not loaded: " + failure;
  throw PluginError(message);
}

std::vector<const ComponentInfo*> Registry::List(const std::string& interface_name) const {
  std::vector<const ComponentInfo*> out;
  for (const auto& [key, info] : entries_) {
    if (interface_name.empty() || key.first == interface_name) out.push_back(&info);
  }
  return out;
}

std::shared_ptr<Component> Registry::CreateComponent(const std::string& interface_name,
                                                     const std::string& name,
                                                     const YAML::Node& params) const {
  const ComponentInfo& info = Find(interface_name, name);
  const Params resolved = Params::Resolve(info.params, params, interface_name + " '" + name + "'");
  std::unique_ptr<Component> made = info.factory(resolved);
  if (!made) throw PluginError(info.source + ": factory of " + interface_name + " '" + name + "' returned null");
  made->component_name_ = info.name;
  made->interface_name_ = info.interface_name;
  made->params_ = resolved;
  // The deleter holds the library, so the plugin's code outlives every object it made.
  std::shared_ptr<LoadedLibrary> library = info.library;
  return std::shared_ptr<Component>(made.release(), [library](Component* c) { delete c; });
}

void Registry::ThrowWrongType(const std::string& interface_name, const std::string& name) {
  throw PluginError(interface_name + " '" + name +
                    "' was registered as that interface but the object it made does not derive from it; "
                    "rebuild the plugin against this framework");
}

}  // namespace prefmarl
