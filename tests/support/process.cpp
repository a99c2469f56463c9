#include "support/process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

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

std::string ProcessTempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(PREFMARL_BINARY_DIR) / "test_tmp" / (name + "_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

void ExpectRefusal(const std::string& arguments, const std::string& expected, const std::string& must_not_exist) {
  SCOPED_TRACE(arguments);
  const CommandResult r = RunCli(arguments);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(must_not_exist)) << "a refused command created " << must_not_exist;
}

}  // namespace prefmarl::testing
