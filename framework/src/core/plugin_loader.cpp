#include "prefmarl/core/plugin_loader.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plugin.hpp"

namespace prefmarl {
namespace fs = std::filesystem;

LoadedLibrary::LoadedLibrary(std::string path, void* handle, std::string plugin_name)
    : path_(std::move(path)), handle_(handle), plugin_name_(std::move(plugin_name)) {}

LoadedLibrary::~LoadedLibrary() {
  if (handle_) dlclose(handle_);
}

std::vector<std::string> DefaultPluginFolders() {
  std::vector<std::string> folders;
  if (const char* env = std::getenv("PREFMARL_PLUGIN_PATH")) {
    std::stringstream list(env);
    std::string item;
    while (std::getline(list, item, ':')) {
      if (item.empty()) continue;
      std::error_code ec;
      const fs::path absolute = fs::absolute(item, ec);
      folders.push_back(ec ? item : absolute.lexically_normal().string());
    }
  }
  folders.push_back(PREFMARL_PLUGIN_BUILD_DIR);
  folders.push_back(PREFMARL_PLUGIN_INSTALL_DIR);
  std::vector<std::string> unique;
  for (auto& f : folders) {
    if (std::find(unique.begin(), unique.end(), f) == unique.end()) unique.push_back(f);
  }
  return unique;
}

namespace {

// Closes a dlopen handle unless released: nothing leaks when a check below fails.
struct HandleGuard {
  void* handle;
  ~HandleGuard() {
    if (handle) dlclose(handle);
  }
};

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  return ec ? path : canonical.string();
}

// While a library's static initialisers run inside dlopen(), a crash there would end the process
// with no word of which library it was: this says it on stderr first.
class CrashNote {
 public:
  explicit CrashNote(const std::string& path) {
    std::snprintf(note_, sizeof(note_), "prefmarl: crashed while loading plugin library %s\n", path.c_str());
    struct sigaction action {};
    action.sa_handler = Report;
    sigemptyset(&action.sa_mask);
    action.sa_flags = static_cast<int>(SA_RESETHAND);  // the signal's default action follows
    for (std::size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &action, &previous_[i]);
  }
  ~CrashNote() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &previous_[i], nullptr);
  }
  CrashNote(const CrashNote&) = delete;
  CrashNote& operator=(const CrashNote&) = delete;

 private:
  static constexpr std::array<int, 5> kSignals = {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT};
  static void Report(int signal_number) {
    (void)!::write(STDERR_FILENO, note_, std::strlen(note_));
    std::raise(signal_number);
  }
  static inline char note_[4200];
  std::array<struct sigaction, kSignals.size()> previous_{};
};

}  // namespace

void LoadPlugin(const std::string& path, Registry& registry) {
  const std::string key = Canonical(path);
  if (registry.IsLoaded(key)) return;
  Log().debug("loading plugin library {}", path);
  CrashNote crash_note(path);
  dlerror();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw PluginError("cannot load plugin library " + path + ": " + (why ? why : "unknown dlopen error"));
  }
  HandleGuard guard{handle};
  using Hook = const prefmarl_plugin_descriptor* (*)();
  dlerror();
  auto hook = reinterpret_cast<Hook>(dlsym(handle, PREFMARL_PLUGIN_HOOK_SYMBOL));
  if (!hook) {
    throw PluginError("plugin library " + path + " does not export the symbol '" +
                      PREFMARL_PLUGIN_HOOK_SYMBOL +
                      "': it is missing or not externally visible (define it with PREFMARL_PLUGIN(...))");
  }
  const prefmarl_plugin_descriptor* descriptor = hook();
  if (!descriptor) throw PluginError("plugin library " + path + ": the plugin hook returned null");
  const std::string plugin_name = descriptor->plugin_name ? descriptor->plugin_name : "";
  if (descriptor->api_version != PREFMARL_PLUGIN_API_VERSION) {
    throw PluginError("plugin library " + path + " (plugin '" + plugin_name + "') was built for plugin API version " +
                      std::to_string(descriptor->api_version) + " but this prefmarl uses version " +
                      std::to_string(PREFMARL_PLUGIN_API_VERSION) +
                      "; rebuild the plugin (docs/plugins.md, \"Plugin API versions\", says what changed)");
  }
  PluginRegistrar registrar(path);
  if (!descriptor->register_components) {
    throw PluginError("plugin library " + path + ": the descriptor has no register_components function");
  }
  descriptor->register_components(&registrar);
  auto& components = registrar.Components();
  if (components.empty()) {
    throw PluginError("plugin library " + path + " (plugin '" + plugin_name + "') registers no components");
  }
  // All or nothing: check every name before adding any.
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& info : components) {
    try {
      registry.CheckNew(info);
    } catch (const PluginError& e) {
      registry.NoteContested(info.interface_name, info.name, e.what());
      throw;
    }
    if (!seen.insert({info.interface_name, info.name}).second) {
      throw PluginError("plugin library " + path + " registers " + info.interface_name + " '" +
                        info.name + "' twice");
    }
  }
  guard.handle = nullptr;
  auto library = std::make_shared<LoadedLibrary>(path, handle, plugin_name);
  for (auto& info : components) {
    info.library = library;
    registry.Add(std::move(info));
  }
  registry.NoteLoaded(key);
}

int LoadPlugins(Registry& registry, const std::vector<std::string>& folders_in) {
  const std::vector<std::string> folders = folders_in.empty() ? DefaultPluginFolders() : folders_in;
  std::vector<std::string> searched = registry.SearchedFolders();
  int loaded = 0;
  for (const auto& folder : folders) {
    if (std::find(searched.begin(), searched.end(), folder) == searched.end()) searched.push_back(folder);
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string file = entry.path().filename().string();
      if (entry.is_regular_file() && file.rfind("prefmarl_", 0) == 0 && entry.path().extension() == ".so") {
        files.push_back(entry.path().string());
      }
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) {
      try {
        LoadPlugin(file, registry);
        ++loaded;
      } catch (const PluginError& e) {
        registry.NoteLoadFailure(e.what());
      }
    }
  }
  registry.NoteSearchedFolders(searched);
  return loaded;
}

Registry& LoadedRegistry() {
  static Registry& registry = [] () -> Registry& {
    Registry& global = Registry::Global();
    RegisterBuiltinComponents(global);
    // A folder of PREFMARL_PLUGIN_PATH that is not there is most likely a typo: say so.
    if (const char* env = std::getenv("PREFMARL_PLUGIN_PATH")) {
      std::stringstream list(env);
      for (std::string item; std::getline(list, item, ':');) {
        std::error_code ec;
        if (item.empty() || fs::is_directory(item, ec)) continue;
        Log().warn("PREFMARL_PLUGIN_PATH names '{}', which is {}; it is skipped", item,
                   fs::exists(item, ec) ? "a file, not a folder" : "not there");
      }
    }
    LoadPlugins(global);
    // Said once per process, whatever the command: a library that did not load may be the one
    // the user meant, or its absence may change which library provides a name.
    for (const auto& failure : global.LoadFailures()) Log().warn("plugin not loaded: {}", failure);
    return global;
  }();
  return registry;
}

Registry& GivenOrLoaded(Registry* registry) { return registry ? *registry : LoadedRegistry(); }

}  // namespace prefmarl
