#include "support/process.hpp"

#include <sys/wait.h>

#include <array>
#include <cstdio>

namespace prefmarl::testing {

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

CommandResult RunCli(const std::string& arguments) {
  return RunCommand(std::string("'") + PREFMARL_CLI + "' " + arguments);
}

}  // namespace prefmarl::testing
