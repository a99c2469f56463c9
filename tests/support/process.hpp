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

// Runs the built prefmarl CLI with `arguments` under a limit on the size of the files it writes
// (RLIMIT_FSIZE of `kib` KiB, with SIGXFSZ ignored), so that a write past the limit fails as it
// does on a full disk, with EFBIG ("File too large"), and the process goes on to report it.
CommandResult RunCliWithFileSizeLimit(const std::string& arguments, int kib);

// Expects `command` (a command line without --out) given --out of an existing file, and --out of
// a folder that cannot be made (under /proc, which takes none, even from root), to be refused with
// exit status 1 (bad input, not 2, an internal error) in one line naming the path, creating nothing.
void ExpectUnusableOutFolderRefused(const std::string& command, const std::string& temp_dir);

// Holds `folder`/lock as a running train, reproduce or sweep holds it (an exclusive flock, this
// process's pid written in it) until destroyed; `folder` is created. The test fails when it cannot.
class HeldFolderLock {
 public:
  explicit HeldFolderLock(const std::string& folder);
  ~HeldFolderLock();
  HeldFolderLock(const HeldFolderLock&) = delete;
  HeldFolderLock& operator=(const HeldFolderLock&) = delete;
  // The pid in the lock file.
  const std::string& Pid() const { return pid_; }

 private:
  int fd_ = -1;
  std::string pid_;
};

// <build>/test_tmp/<name>_<pid>/, created: one folder per test process, since CTest runs the
// tests of one program in parallel processes.
std::string ProcessTempDir(const std::string& name);

// Expects the CLI to refuse `arguments`: a non-zero exit, one line of output containing
// `expected`, and `must_not_exist` (the folder the command would write) not created.
void ExpectRefusal(const std::string& arguments, const std::string& expected, const std::string& must_not_exist);

}  // namespace prefmarl::testing
