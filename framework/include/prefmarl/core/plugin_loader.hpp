// Finding and loading plugin libraries (pluginlib / gz-plugin style).
//
// The loader searches, in order: the folders in $PREFMARL_PLUGIN_PATH (colon-separated), the
// build tree's plugin folder, and the install prefix's plugin folder. Every file named
// `prefmarl_*.so` there is a plugin. Each library stays loaded while the registry holds its
// components or any object made from them lives.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "prefmarl/core/registry.hpp"

namespace prefmarl {

// An open dlopen handle; closed when the last owner lets go.
class LoadedLibrary {
 public:
  LoadedLibrary(std::string path, void* handle, std::string plugin_name);
  ~LoadedLibrary();
  LoadedLibrary(const LoadedLibrary&) = delete;
  LoadedLibrary& operator=(const LoadedLibrary&) = delete;
  const std::string& Path() const { return path_; }
  const std::string& PluginName() const { return plugin_name_; }

 private:
  std::string path_;
  void* handle_;
  std::string plugin_name_;
};

// The folders searched by default, in order, without duplicates.
std::vector<std::string> DefaultPluginFolders();

// Loads one plugin library into `registry`. Throws PluginError when the library does not load
// (dlerror text and path), lacks the hook, has another API version (both numbers), or declares
// a component that already exists (both libraries). On error nothing is registered.
void LoadPlugin(const std::string& path, Registry& registry);

// Loads every plugin in `folders` (DefaultPluginFolders() when empty). A library that fails is
// recorded in registry.LoadFailures() and skipped, so one broken plugin does not hide the rest.
// Returns the number of libraries loaded. Loading the same file twice is a no-op.
int LoadPlugins(Registry& registry, const std::vector<std::string>& folders = {});

}  // namespace prefmarl

namespace prefmarl {

// Adds the components built into the framework (the `random` policy) to `registry`.
void RegisterBuiltinComponents(Registry& registry);

// Registry::Global() with the built-in components and every plugin of DefaultPluginFolders()
// loaded (done once, on first call).
Registry& LoadedRegistry();

// The registry a stage's options give it (`registry`, not owned), or LoadedRegistry() when they
// give none (null).
Registry& GivenOrLoaded(Registry* registry);

}  // namespace prefmarl
