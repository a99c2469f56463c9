// Registry of components by interface and name, in the manner of OpenSpiel's game registry.
//
//   auto evaluator = Registry::Global().Create<Evaluator>("crossing", yaml_params);
//
// Components come from plugin libraries (see plugin.hpp and plugin_loader.hpp) or are built into
// the framework. A name is unique within an interface: registering it twice is refused with both
// sources named. Asking for an unknown name lists the names that exist and the plugin folders
// that were searched.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl {

class LoadedLibrary;  // plugin_loader.hpp

// The interfaces components implement: "algorithm", "environment", "evaluator", "policy",
// "query_selector", "reward_model", "teacher".
const std::vector<std::string>& InterfaceNames();

using ComponentFactory = std::function<std::unique_ptr<Component>(const Params&)>;

// What a plugin (or the framework) declares about one component.
struct ComponentInfo {
  // Keeps the plugin loaded while the entry exists. Declared first so that it is destroyed last,
  // after the factory whose code lives in the library.
  std::shared_ptr<LoadedLibrary> library;
  std::string interface_name;  // "environment", "policy", "evaluator", "reward_model", "algorithm", ...
  std::string name;            // short name used in configs, e.g. "in_circle"
  std::string summary;         // one line for `prefmarl plugins`
  ParamSpecs params;           // declared parameters (see params.hpp)
  ComponentFactory factory;
  std::string source;  // library path, or "<built-in>"
};

class Registry {
 public:
  // The process-wide registry that the CLI and plugins use.
  static Registry& Global();

  Registry() = default;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // Adds a component; throws PluginError if (interface, name) exists (naming both sources).
  void Add(ComponentInfo info);
  // Throws the error Add() would throw for `info`, without adding it.
  void CheckNew(const ComponentInfo& info) const;

  bool Contains(const std::string& interface_name, const std::string& name) const;
  // Throws PluginError listing the available names and SearchedFolders() when missing, or the
  // interfaces when `interface_name` is none of them.
  const ComponentInfo& Find(const std::string& interface_name, const std::string& name) const;
  // Every component of one interface (all interfaces when empty), sorted by interface and name.
  std::vector<const ComponentInfo*> List(const std::string& interface_name = "") const;

  // Resolves `params` against the declared parameters and calls the factory. The returned object
  // keeps its plugin library loaded for as long as it lives.
  std::shared_ptr<Component> CreateComponent(const std::string& interface_name,
                                             const std::string& name,
                                             const YAML::Node& params) const;
  template <typename Interface>
  std::shared_ptr<Interface> Create(const std::string& name,
                                    const YAML::Node& params = YAML::Node()) const {
    auto component = CreateComponent(Interface::kInterfaceName, name, params);
    auto typed = std::dynamic_pointer_cast<Interface>(component);
    if (!typed) ThrowWrongType(Interface::kInterfaceName, name);
    return typed;
  }

  // Folders the plugin loader searched, and libraries that failed to load, for error messages.
  void NoteSearchedFolders(std::vector<std::string> folders) { searched_folders_ = std::move(folders); }
  const std::vector<std::string>& SearchedFolders() const { return searched_folders_; }
  void NoteLoadFailure(std::string message) { load_failures_.push_back(std::move(message)); }
  const std::vector<std::string>& LoadFailures() const { return load_failures_; }
  // A name two libraries both declare: Find() then refuses it with `message` (naming both), rather
  // than quietly using the library that happened to load first.
  void NoteContested(const std::string& interface_name, const std::string& name, std::string message) {
    contested_[{interface_name, name}] = std::move(message);
  }
  // Canonical paths of the plugin libraries already loaded into this registry.
  bool IsLoaded(const std::string& path) const { return loaded_libraries_.count(path) != 0; }
  void NoteLoaded(const std::string& path) { loaded_libraries_.insert(path); }

 private:
  [[noreturn]] static void ThrowWrongType(const std::string& interface_name, const std::string& name);
  std::map<std::pair<std::string, std::string>, ComponentInfo> entries_;
  std::vector<std::string> searched_folders_;
  std::vector<std::string> load_failures_;
  std::set<std::string> loaded_libraries_;
  std::map<std::pair<std::string, std::string>, std::string> contested_;
};

}  // namespace prefmarl
