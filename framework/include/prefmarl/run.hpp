// Run folders: runs/<name>/ with the resolved config (config.yaml), a log (log.txt), metrics.csv,
// checkpoints/ and whatever figures and reports a command writes. Everything a run produces is
// determined by config.yaml (which includes the seed), so a run can be repeated from its folder.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace prefmarl {

// <run_dir>/checkpoints/step_<env steps, 12 digits>.h5
std::string CheckpointPath(const std::string& run_dir, int64_t env_steps);
// The checkpoint of `run_dir` with the most env steps ("" when there is none).
std::string LatestCheckpoint(const std::string& run_dir);

class RunDirectory {
 public:
  // Creates `path` (and checkpoints/), saves `config` as config.yaml and adds log.txt to the log.
  // A fresh run refuses a folder that already has a config.yaml (pass resume, or another name).
  // With `resume`, the folder must exist and its config.yaml must equal `config` except for
  // total_env_steps (raising it extends the run; config.yaml is updated); the log is appended to.
  static RunDirectory Open(const std::string& path, const YAML::Node& config, bool resume);

  const std::string& Root() const { return root_; }
  std::string File(const std::string& name) const { return root_ + "/" + name; }
  std::string CheckpointPath(int64_t env_steps) const { return prefmarl::CheckpointPath(root_, env_steps); }
  std::string LatestCheckpoint() const { return prefmarl::LatestCheckpoint(root_); }

 private:
  explicit RunDirectory(std::string root) : root_(std::move(root)) {}
  std::string root_;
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
