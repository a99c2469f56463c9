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

// <build>/test_tmp/<name>_<pid>/, created: one folder per test process, since CTest runs the
// tests of one program in parallel processes.
std::string ProcessTempDir(const std::string& name);

// Expects the CLI to refuse `arguments`: a non-zero exit, one line of output containing
// `expected`, and `must_not_exist` (the folder the command would write) not created.
void ExpectRefusal(const std::string& arguments, const std::string& expected, const std::string& must_not_exist);

}  // namespace prefmarl::testing
