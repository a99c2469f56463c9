// Running the prefmarl CLI (or any command) from a test and capturing what it printed.
#pragma once

#include <string>

namespace prefmarl::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `command` through /bin/sh, stdout and stderr captured together.
CommandResult RunCommand(const std::string& command);

// Runs the built prefmarl CLI with `arguments` (already shell-quoted as needed).
CommandResult RunCli(const std::string& arguments);

}  // namespace prefmarl::testing
