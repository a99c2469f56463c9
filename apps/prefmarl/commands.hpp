// The command table of the prefmarl CLI. Each command lives in its own cmd_<name>.cpp and
// registers a setup function at static-initialisation time (fine here: these files are linked
// straight into the executable, never through a static archive or a plugin).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace prefmarl::cli {

// Options every command sees.
struct GlobalOptions {
  std::string log_level = "info";
};

// A setup function adds its subcommand to `app` and sets its callback. Callbacks report errors by
// throwing (prefmarl::Error subclasses); main() prints one line and exits non-zero.
using CommandSetup = std::function<void(CLI::App& app, const GlobalOptions& global)>;

struct CommandRegistration {
  CommandRegistration(std::string name, CommandSetup setup);
};

const std::vector<std::pair<std::string, CommandSetup>>& Commands();

// For --seed options: a decimal whole number from 0 to 2^64 - 1. (CLI11 alone reads "-1" as
// 2^64 - 1, a number past the range as the largest one, and "010" as octal.)
CLI::Validator SeedValidator();

// For --set options: "a.b.c=value" (config.hpp's OverrideProblem()), so that a malformed one is a
// usage error like any flag value that does not parse.
CLI::Validator OverrideValidator();

}  // namespace prefmarl::cli
