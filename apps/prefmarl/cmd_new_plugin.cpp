// `prefmarl new-plugin evaluator|reward_model|environment|query_selector|teacher NAME --out DIR`: writes an out-of-tree
// plugin (CMakeLists.txt, NAME.cpp, NAME_test.cpp) that builds against prefmarl, loads, and passes
// `prefmarl check-plugin` as it is.
#include <stdlib.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "new_plugin/plugin_templates.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::cli {
namespace {

namespace fs = std::filesystem;

bool IsIdentifier(const std::string& name) {
  if (name.empty() || !(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  return std::all_of(name.begin(), name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

// "my_rule" -> "MyRule".
std::string ClassName(const std::string& name) {
  std::string out;
  bool upper = true;
  for (char c : name) {
    if (c == '_') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return out.empty() ? "Component" : out;
}

std::string Substitute(std::string text, const std::vector<std::pair<std::string, std::string>>& values) {
  for (const auto& [key, value] : values) {
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size())) {
      text.replace(at, key.size(), value);
    }
  }
  return text;
}

// The folder of the prefmarlConfig.cmake that belongs to this executable: the build tree's when
// it runs from one, the installed package's when installed; empty for a binary copied elsewhere.
std::string PackageConfigFolder() {
  std::error_code ec;
  const fs::path executable = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  for (const char* relative : {PREFMARL_PACKAGE_CONFIG_FROM_BUILD_BIN, PREFMARL_PACKAGE_CONFIG_FROM_INSTALL_BIN}) {
    fs::path folder = (executable.parent_path() / relative).lexically_normal();
    if (!folder.has_filename()) folder = folder.parent_path();  // "bin/.." normalises to "build/"
    if (fs::is_regular_file(folder / "prefmarlConfig.cmake", ec)) return folder.string();
  }
  return "";
}

void NewPlugin(const std::string& kind, const std::string& name, const std::string& out) {
  if (!IsIdentifier(name)) {
    throw ConfigError("new-plugin: NAME '" + name +
                      "' is not an identifier; expected a letter or '_' followed by letters, digits or '_' (e.g. my_rule)");
  }
  const fs::path dir = fs::absolute(out).lexically_normal();
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec))) {
    throw ConfigError("new-plugin: --out " + out + " exists and is not an empty folder; name a new or an empty one");
  }
  const std::vector<std::pair<std::string, std::string>> values = {
      {"@NAME@", name}, {"@CLASS@", ClassName(name)}, {"@KIND@", kind},
      {"@PLUGIN_LIBRARIES@", kind == "reward_model" ? " LIBRARIES prefmarl::reward"
                             : kind == "evaluator"  ? " LIBRARIES prefmarl::usv_domain"
                                                    : ""}};
  const std::vector<std::pair<std::string, std::string>> files = {
      {"CMakeLists.txt", "CMakeLists.txt.in"}, {name + ".cpp", kind + ".cpp.in"}, {name + "_test.cpp", kind + "_test.cpp.in"}};
  // Written into a folder beside DIR and renamed into place whole, so DIR never holds part of it.
  fs::create_directories(dir.parent_path(), ec);
  std::string staging = (dir.parent_path() / ("." + dir.filename().string() + ".new-XXXXXX")).string();
  if (!mkdtemp(staging.data())) throw FileError("new-plugin: cannot create a folder beside " + dir.string());
  const mode_t mask = umask(0);  // mkdtemp makes the folder private; give it the usual permissions
  umask(mask);
  fs::permissions(staging, fs::perms::all & ~static_cast<fs::perms>(mask), ec);
  try {
    for (const auto& [file, template_name] : files) {
      WriteFileAtomically(staging + "/" + file, Substitute(PluginTemplates().at(template_name), values));
    }
    if (fs::exists(dir)) fs::remove(dir);  // empty, checked above
    fs::rename(staging, dir);
  } catch (const std::exception& e) {
    fs::remove_all(staging, ec);
    throw FileError("new-plugin: cannot write " + dir.string() + ": " + e.what());
  }
  const std::string package_config = PackageConfigFolder();
  std::cout << "wrote the " << kind << " plugin '" << name << "' to " << dir.string() << ": CMakeLists.txt, " << name
            << ".cpp, " << name << "_test.cpp\n"
            << "build and check it (docs/plugins.md):\n"
            << "  cmake -S " << dir.string() << " -B " << (dir / "build").string()
            << " -Dprefmarl_DIR="
            << (package_config.empty() ? "<prefmarl build folder, or <prefix>/lib/cmake/prefmarl>" : package_config) << "\n"
            << "  cmake --build " << (dir / "build").string() << " && ctest --test-dir " << (dir / "build").string() << "\n"
            << "  prefmarl check-plugin " << (dir / "build" / "plugins" / ("prefmarl_" + name + ".so")).string() << "\n";
}

const CommandRegistration kNewPlugin("new-plugin", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("new-plugin", "Write a buildable out-of-tree plugin: an evaluator, a reward model, an environment, a query selector or a teacher");
  auto kind = std::make_shared<std::string>();
  auto name = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("kind", *kind, "evaluator, reward_model, environment, query_selector or teacher")
      ->required()
      ->check(CLI::IsMember({"evaluator", "reward_model", "environment", "query_selector", "teacher"}));
  cmd->add_option("name", *name, "The plugin's and the component's name, an identifier (e.g. my_rule)")->required();
  cmd->add_option("--out", *out, "Folder to write, new or empty")->required();
  cmd->callback([=] { NewPlugin(*kind, *name, *out); });
});

}  // namespace
}  // namespace prefmarl::cli
