// Writing a plugin: the one thing a plugin library exports.
//
// A plugin is a shared library (built as a CMake MODULE, see cmake/prefmarl.cmake) that
// exports exactly one C-linkage function, `prefmarl_plugin_hook`, returning a descriptor. The
// loader reads the descriptor's API version before it touches anything else, and refuses a
// library built against another version of this header (both numbers are named). Only then does
// it call `register_components`, which adds the plugin's components to a registrar.
//
// At the bottom of the plugin's source file (usually one per plugin):
//
//   PREFMARL_PLUGIN("my_evaluators") {
//     registrar.Add<prefmarl::Evaluator>("my_criterion", "Good iff ...", MyCriterion::Params(),
//         [](const prefmarl::Params& p) { return std::make_unique<MyCriterion>(p); });
//   }
//
// Registration happens through the hook, never through static initialisers, so nothing is lost
// to the linker and nothing registers twice.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "prefmarl/core/registry.hpp"

// Bump whenever an interface, the registrar, any type crossing the plugin boundary or a function
// plugins call changes; docs/plugins.md ("Plugin API versions") says what each version changed.
#define PREFMARL_PLUGIN_API_VERSION 5

extern "C" {
// The descriptor a plugin hook returns. Plain C: the loader can read `api_version` and
// `plugin_name` from a library built against any version of this header (they keep their place).
struct prefmarl_plugin_descriptor {
  uint32_t api_version;
  const char* plugin_name;
  // Called with a prefmarl::PluginRegistrar* once the version has been checked.
  void (*register_components)(void* registrar);
};
}

#define PREFMARL_PLUGIN_HOOK_SYMBOL "prefmarl_plugin_hook"

namespace prefmarl {

// Collects the components a plugin declares; the loader adds them to the registry together (a
// library whose components clash with existing ones adds none of them).
class PluginRegistrar {
 public:
  explicit PluginRegistrar(std::string source) : source_(std::move(source)) {}

  template <typename Interface, typename Factory>
  void Add(std::string name, std::string summary, ParamSpecs params, Factory factory) {
    ComponentInfo info;
    info.interface_name = Interface::kInterfaceName;
    info.name = std::move(name);
    info.summary = std::move(summary);
    info.params = std::move(params);
    info.factory = [factory](const Params& p) -> std::unique_ptr<Component> { return factory(p); };
    info.source = source_;
    components_.push_back(std::move(info));
  }

  std::vector<ComponentInfo>& Components() { return components_; }

 private:
  std::string source_;
  std::vector<ComponentInfo> components_;
};

}  // namespace prefmarl

#define PREFMARL_PLUGIN_EXPORT __attribute__((visibility("default")))

// Defines the hook of a plugin named `plugin_name`; the block that follows receives
// `prefmarl::PluginRegistrar& registrar`.
#define PREFMARL_PLUGIN(plugin_name)                                                        \
  static void PrefmarlRegisterComponents(::prefmarl::PluginRegistrar& registrar);          \
  static void PrefmarlRegisterTrampoline(void* registrar) {                                \
    PrefmarlRegisterComponents(*static_cast<::prefmarl::PluginRegistrar*>(registrar));     \
  }                                                                                        \
  extern "C" PREFMARL_PLUGIN_EXPORT const prefmarl_plugin_descriptor* prefmarl_plugin_hook() { \
    static const prefmarl_plugin_descriptor descriptor{PREFMARL_PLUGIN_API_VERSION,         \
                                                       plugin_name,                          \
                                                       &PrefmarlRegisterTrampoline};         \
    return &descriptor;                                                                      \
  }                                                                                          \
  static void PrefmarlRegisterComponents(::prefmarl::PluginRegistrar& registrar)
