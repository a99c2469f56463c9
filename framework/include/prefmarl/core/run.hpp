// Run folders: runs/<name>/ with the resolved config (config.yaml), a log (log.txt), metrics.csv,
// checkpoints/ and whatever figures and reports a command writes. Everything a run produces is
// determined by config.yaml (which includes the seed), so a run can be repeated from its folder.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace prefmarl {

// <run_dir>/checkpoints/step_<env steps, 12 digits>.h5
std::string CheckpointPath(const std::string& run_dir, int64_t env_steps);
// The checkpoints of `run_dir`, oldest (fewest env steps) first.
std::vector<std::string> Checkpoints(const std::string& run_dir);
// The checkpoint of `run_dir` with the most env steps ("" when there is none).
std::string LatestCheckpoint(const std::string& run_dir);
// The env steps in a checkpoint's file name (-1 when the name is not step_<digits>.h5).
int64_t CheckpointSteps(const std::string& checkpoint_path);
// Removes all but the `keep` newest checkpoints of `run_dir` (keep >= 1; 0 keeps them all), so a
// long run keeps a bounded number of files. The newest is the final one, and the one --resume
// reads. Returns how many were removed.
int PruneCheckpoints(const std::string& run_dir, int64_t keep);

// A file a run reads (a policy, a reward model, an episode dataset): `what` names it in messages,
// e.g. the config key that gave it ("finetune.reward_model").
struct RunInput {
  std::string what;
  std::string path;
};

// Takes an exclusive lock (flock) on `lock_path`, creating it, and writes this process's pid into
// it; the lock is held until the last copy of the result is gone (or the process ends, however
// it ends). When another process holds it, throws ConfigError "<subject> is in use by process
// <pid> (lock <lock_path>); <advice>".
std::shared_ptr<const int> LockFile(const std::string& lock_path, const std::string& subject,
                                    const std::string& advice);

// The names RunDirectory writes in a run folder (config.yaml, log.txt, metrics.csv, lock,
// checkpoints) followed by `command_files`, those the command adds: what a run folder owns, for
// CheckOutputFolder (output_file.hpp).
std::vector<std::string> RunFolderNames(const std::vector<std::string>& command_files);

// Creates `folder` (and its parents) for a command's output. FileError naming the folder and why
// when it cannot: a file of that name exists, or what the system says (a read-only file system,
// no permission).
void CreateOutputFolder(const std::string& folder);

// The exclusive lock of a folder that one process writes at a time (a run, a reproduction, a
// sweep): `folder`/lock, holding the holder's pid. Held for the life of the object and its copies.
class FolderLock {
 public:
  // Takes the lock of the existing `folder`. A second process is refused (ConfigError) naming the
  // folder and the holder's pid.
  explicit FolderLock(const std::string& folder);

 private:
  std::shared_ptr<const int> fd_;  // the locked file descriptor, closed (unlocked) with the last copy
};

class RunDirectory {
 public:
  // Creates `path` (and checkpoints/), takes the run's lock (FolderLock) for the life of the
  // returned object, saves `config` as config.yaml and adds log.txt to the log. A second process
  // on the same folder is refused with the holder's pid. What a killed writer left (FILE.h5.tmp,
  // FILE.tmp.PID of a process that is gone) is removed.
  // A folder with neither a checkpoint nor a row in metrics.csv is a run that never got going
  // (stopped by an error found after the folder was made): a fresh start or --resume begins it
  // again (config.yaml is replaced). Otherwise a fresh run is refused (pass resume, or another
  // name), and with `resume` config.yaml must equal `config` except for
  // total_env_steps, which may grow (config.yaml is updated) but not fall below the env steps of
  // the newest checkpoint. Refusals are ConfigError naming the keys that differ.
  // A run that starts records the content fingerprint (FileFingerprint) of each of `inputs` in
  // inputs.yaml; a resume refuses (ConfigError naming the input and its file) when one of them is
  // not the file the run started from. A run from before inputs were recorded is resumed with a
  // warning, and its inputs are recorded then.
  static RunDirectory Open(const std::string& path, const YAML::Node& config, bool resume,
                           const std::vector<RunInput>& inputs = {});

  const std::string& Root() const { return root_; }
  std::string File(const std::string& name) const { return root_ + "/" + name; }
  std::string CheckpointPath(int64_t env_steps) const { return prefmarl::CheckpointPath(root_, env_steps); }
  std::string LatestCheckpoint() const { return prefmarl::LatestCheckpoint(root_); }
  // Whether the run has a checkpoint to continue from.
  bool Started() const { return !LatestCheckpoint().empty(); }

 private:
  RunDirectory(std::string root, FolderLock lock) : root_(std::move(root)), lock_(std::move(lock)) {}
  std::string root_;
  FolderLock lock_;
};

// metrics.csv: a header of column names, then one row per report, flushed at every row so that
// an interrupted run keeps what it measured.
class MetricsCsv {
 public:
  // Creates the file with its header, or (resume) keeps the rows whose first column (env steps)
  // is <= `resume_step` and appends after them, so that a resumed run's file equals the file of
  // an uninterrupted run.
  MetricsCsv(const std::string& path, std::vector<std::string> columns, bool resume = false,
             int64_t resume_step = 0);
  void Write(const std::vector<double>& values);
  const std::vector<std::string>& Columns() const { return columns_; }

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::ofstream out_;
};

}  // namespace prefmarl
