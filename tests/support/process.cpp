#include "support/process.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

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

CommandResult RunCliWithFileSizeLimit(const std::string& arguments, int kib) {
  // An ignored signal stays ignored across exec; bash counts ulimit -f in KiB.
  return RunCommand("exec bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(kib) + "; exec '" + PREFMARL_CLI + "' " +
                    arguments + "\"");
}

void ExpectUnusableOutFolderRefused(const std::string& command, const std::string& temp_dir) {
  const std::string file = temp_dir + "/a_file";
  std::ofstream(file) << "not a folder\n";
  const std::string unmakeable = "/proc/prefmarl-test-" + std::to_string(::getpid());
  for (const auto& [out, expected] : {std::pair<std::string, std::string>{file, file + ": exists and is not a folder"},
                                      {unmakeable, unmakeable + ": cannot create the folder: "}}) {
    ExpectRefusal(command + " --out " + out, expected, out + "/lock");
    EXPECT_EQ(RunCli(command + " --out " + out).exit_code, 1) << command << " --out " << out;
  }
}

HeldFolderLock::HeldFolderLock(const std::string& folder) : pid_(std::to_string(::getpid())) {
  std::filesystem::create_directories(folder);
  fd_ = ::open((folder + "/lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  EXPECT_GE(fd_, 0) << folder;
  EXPECT_EQ(::flock(fd_, LOCK_EX | LOCK_NB), 0) << folder;
  EXPECT_EQ(::write(fd_, pid_.data(), pid_.size()), static_cast<ssize_t>(pid_.size())) << folder;
}

HeldFolderLock::~HeldFolderLock() {
  if (fd_ >= 0) ::close(fd_);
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
