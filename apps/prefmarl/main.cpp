// prefmarl: the command-line program, thin over the framework library.
#include <cstdio>
#include <exception>
#include <iostream>

#include <yaml-cpp/yaml.h>

#include "commands.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/logging.hpp"
#include "prefmarl/version.hpp"

namespace prefmarl::cli {

std::vector<std::pair<std::string, CommandSetup>>& MutableCommands() {
  static std::vector<std::pair<std::string, CommandSetup>> commands;
  return commands;
}

const std::vector<std::pair<std::string, CommandSetup>>& Commands() { return MutableCommands(); }

CommandRegistration::CommandRegistration(std::string name, CommandSetup setup) {
  MutableCommands().emplace_back(std::move(name), std::move(setup));
}

}  // namespace prefmarl::cli

int main(int argc, char** argv) {
  using namespace prefmarl;
  CLI::App app{"prefmarl: fine-tuning multi-agent policies from human preference feedback"};
  app.set_version_flag("--version", std::string("prefmarl ") + prefmarl::VersionString());
  app.require_subcommand(1);
  cli::GlobalOptions global;
  app.add_option("--log-level", global.log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  app.parse_complete_callback([&] { SetLogLevel(global.log_level); });
  for (const auto& [name, setup] : cli::Commands()) setup(app, global);
  // CLI11 reports an unknown command as "A subcommand is required"; name it and the commands.
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--log-level") {
      ++i;
      continue;
    }
    if (arg.empty() || arg[0] == '-') continue;
    bool known = false;
    std::string names;
    for (const auto& [name, setup] : cli::Commands()) {
      known = known || name == arg;
      names += (names.empty() ? "" : ", ") + name;
    }
    if (!known) {
      std::fprintf(stderr, "prefmarl: error: unknown command '%s'; commands: %s (see prefmarl --help)\n", arg.c_str(),
                   names.c_str());
      return 1;
    }
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const prefmarl::Error& e) {
    std::fprintf(stderr, "prefmarl: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "prefmarl: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
