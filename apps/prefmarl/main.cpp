// prefmarl: the command-line program, thin over the framework library.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "commands.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/version.hpp"

namespace prefmarl::cli {

std::vector<std::pair<std::string, CommandSetup>>& MutableCommands() {
  static std::vector<std::pair<std::string, CommandSetup>> commands;
  return commands;
}

const std::vector<std::pair<std::string, CommandSetup>>& Commands() { return MutableCommands(); }

CommandRegistration::CommandRegistration(std::string name, CommandSetup setup) {
  MutableCommands().emplace_back(std::move(name), std::move(setup));
}

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string max = std::to_string(UINT64_MAX);
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        const std::string trimmed = digits ? text.substr(std::min(text.find_first_not_of('0'), text.size() - 1)) : "";
        if (digits && (trimmed.size() < max.size() || (trimmed.size() == max.size() && trimmed <= max))) {
          text = trimmed;  // no leading zeros: CLI11 would read them as octal
          return "";
        }
        return "'" + text + "' is not a seed; expected a whole number from 0 to " + max;
      },
      "SEED");
}

CLI::Validator OverrideValidator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string problem = OverrideProblem(text);
        return problem.empty() ? "" : "'" + text + "': " + problem;
      },
      "KEY=VALUE");
}

}  // namespace prefmarl::cli

namespace {

// The exit status of every usage error (unknown command or flag, a flag value that does not
// parse, missing flags), whatever CLI11's own code for it: EX_USAGE of sysexits.h. Errors in what
// the flags name (files, values, configs) exit with 1, internal errors with 2.
constexpr int kUsageExitCode = 64;
constexpr const char* kExitStatusHelp =
    "Exit status: 0 done; 64 usage error (unknown command or flag, a flag value that does not parse, "
    "missing flags); 1 bad input (a file, a value or a config the command refused, named on stderr); "
    "2 internal error.";

// One line for a parse error. For missing flags, every missing flag of the command, not only
// the first CLI11 stops at.
std::string UsageMessage(const CLI::App& app, const CLI::ParseError& error) {
  std::string missing, command = "prefmarl";
  const bool required = dynamic_cast<const CLI::RequiredError*>(&error) != nullptr;
  for (const CLI::App* sub : app.get_subcommands()) {
    command += " " + sub->get_name();
    for (const CLI::Option* option : sub->get_options()) {
      if (required && option->get_required() && option->count() == 0) {
        missing += (missing.empty() ? "" : ", ") + option->get_name();
      }
    }
  }
  if (!missing.empty()) return command + ": missing " + missing + " (see " + command + " --help)";
  return std::string(error.what()) + " (see " + command + " --help)";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace prefmarl;
  CLI::App app{"prefmarl: fine-tuning multi-agent policies from human preference feedback"};
  app.set_version_flag("--version", std::string("prefmarl ") + prefmarl::VersionString());
  app.require_subcommand(1);
  app.footer(kExitStatusHelp);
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
      return kUsageExitCode;
    }
    break;
  }
  // The job this process is a rank of (alone, or under mpirun / srun); a rank that fails ends
  // them all, which would otherwise wait for it forever.
  Communicator* world = nullptr;
  try {
    world = &WorldCommunicator();
  } catch (const prefmarl::Error& e) {
    std::fprintf(stderr, "prefmarl: error: %s\n", e.what());
    return 1;
  }
  auto failed = [world](const char* kind, const char* what, int exit_code) {
    // An error every rank meets (a bad config) is reported once: rank 0 ends the job before the
    // others speak. One that only a rank > 0 meets is reported by that rank, 5 s later: the ranks
    // may reach the same error seconds apart when other work starves them of the cores.
    if (world->Size() > 1 && world->Rank() > 0) std::this_thread::sleep_for(std::chrono::seconds(5));
    std::fprintf(stderr, "prefmarl: %s: %s\n", kind, what);
    if (world->Size() > 1) world->Abort(exit_code);
    return exit_code;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
    std::fprintf(stderr, "prefmarl: error: %s\n", UsageMessage(app, e).c_str());
    return kUsageExitCode;
  } catch (const prefmarl::Error& e) {
    return failed("error", e.what(), 1);
  } catch (const std::exception& e) {
    return failed("internal error", e.what(), 2);
  }
  return 0;
}
