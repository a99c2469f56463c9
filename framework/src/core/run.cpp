#include "prefmarl/core/run.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace fs = std::filesystem;

namespace {
// Text of `node` with every mapping's keys sorted, so that two configs compare equal whatever
// order their keys were written in.
std::string CanonicalText(const YAML::Node& node) {
  if (node.IsMap()) {
    std::map<std::string, std::string> items;
    for (const auto& item : node) items[item.first.as<std::string>()] = CanonicalText(item.second);
    std::string text = "{";
    for (const auto& [key, value] : items) text += key + ": " + value + ", ";
    return text + "}";
  }
  if (node.IsSequence()) {
    std::string text = "[";
    for (const auto& element : node) text += CanonicalText(element) + ", ";
    return text + "]";
  }
  return node.IsScalar() ? node.Scalar() : "~";
}

// The keys (dotted paths) whose values differ between `saved` and `given`, with both values.
void DifferingKeys(const YAML::Node& saved, const YAML::Node& given, const std::string& prefix,
                   std::vector<std::string>& out) {
  if (saved.IsMap() && given.IsMap()) {
    std::map<std::string, std::pair<YAML::Node, YAML::Node>> items;
    for (const auto& item : saved) items[item.first.as<std::string>()].first = item.second;
    for (const auto& item : given) items[item.first.as<std::string>()].second = item.second;
    for (const auto& [key, values] : items) {
      DifferingKeys(values.first, values.second, prefix.empty() ? key : prefix + "." + key, out);
    }
    return;
  }
  const auto text = [](const YAML::Node& node) { return node.IsDefined() ? CanonicalText(node) : "(none)"; };
  if (text(saved) != text(given)) out.push_back(prefix + " (saved " + text(saved) + ", given " + text(given) + ")");
}

// Whether metrics.csv has a row below its header: the run did some work.
bool HasMetricRows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int lines = 0;
  while (lines < 2 && std::getline(in, line)) lines += !line.empty();
  return lines >= 2;
}

// Whether `name` is a temporary a killed writer left: FILE.h5.tmp (h5::File::Create; only the
// holder of the run's lock writes HDF5 files there) or FILE.tmp.PID (WriteFileAtomically) of a
// process that is gone.
bool IsLeftoverTemporary(const std::string& name) {
  if (name.size() > 7 && name.compare(name.size() - 7, 7, ".h5.tmp") == 0) return true;
  const std::size_t marker = name.rfind(".tmp.");
  if (marker == std::string::npos || marker == 0) return false;
  const std::string pid = name.substr(marker + 5);
  if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) return false;
  return ::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH;
}

void RemoveLeftoverTemporaries(const std::string& folder) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec) || !IsLeftoverTemporary(entry.path().filename().string())) continue;
    if (fs::remove(entry.path(), ec)) Log().info("{}: removed, left by a writer that was stopped", entry.path().string());
  }
}

}  // namespace

std::vector<std::string> RunFolderNames(const std::vector<std::string>& command_files) {
  std::vector<std::string> names = {"config.yaml", "inputs.yaml", "log.txt", "metrics.csv", "lock", "checkpoints"};
  names.insert(names.end(), command_files.begin(), command_files.end());
  return names;
}

void CreateOutputFolder(const std::string& folder) {
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    throw FileError(folder + ": exists and is not a folder; give a folder (new or one this command wrote)");
  }
  fs::create_directories(folder, ec);
  if (ec) throw FileError(folder + ": cannot create the folder: " + ec.message());
}

std::shared_ptr<const int> LockFile(const std::string& lock_path, const std::string& subject,
                                    const std::string& advice) {
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw FileError(lock_path + ": cannot open the lock file: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {};
    const ssize_t got = ::pread(fd, pid, sizeof(pid) - 1, 0);
    ::close(fd);
    std::string holder = got > 0 ? std::string(pid, static_cast<std::size_t>(got)) : "";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    throw ConfigError(subject + " is in use by process " + (holder.empty() ? "(unknown)" : holder) + " (lock " +
                      lock_path + "); " + advice);
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd);
    throw FileError(lock_path + ": cannot write the lock file: " + std::strerror(error));
  }
  return std::shared_ptr<const int>(new int(fd), [](const int* held) {
    ::close(*held);
    delete held;
  });
}

FolderLock::FolderLock(const std::string& folder)
    : fd_(LockFile(folder + "/lock", folder + ": the run", "wait for it to finish or stop it")) {}

namespace {

// inputs.yaml: what -> {path, fnv1a64} of each file the run reads.
YAML::Node InputRecord(const std::vector<RunInput>& inputs) {
  YAML::Node record(YAML::NodeType::Map);
  for (const RunInput& input : inputs) {
    record[input.what]["path"] = input.path;
    record[input.what]["fnv1a64"] = FileFingerprint(input.path);
  }
  return record;
}

// Refuses a resume whose inputs are not the files the run started from.
void CheckInputs(const std::string& run, const std::string& record_path, const std::vector<RunInput>& inputs) {
  const YAML::Node record = LoadYamlFile(record_path);
  for (const RunInput& input : inputs) {
    const YAML::Node saved = record[input.what];
    if (!saved.IsMap() || !saved["fnv1a64"].IsScalar()) {
      throw ConfigError(run + ": cannot resume: " + input.what + " (" + input.path + ") is not among the inputs the run "
                        "started with (" + record_path + "); start a new run");
    }
    const std::string path = saved["path"].IsScalar() ? saved["path"].Scalar() : "";
    if (path != input.path) {
      throw ConfigError(run + ": cannot resume: " + input.what + " is " + input.path + ", the run started from " + path +
                        " (" + record_path + "); resume with that file, or start a new run");
    }
    const std::string now = FileFingerprint(input.path), then = saved["fnv1a64"].Scalar();
    if (now != then) {
      throw ConfigError(run + ": cannot resume: " + input.what + " " + input.path +
                        " is not the file the run started from: its content changed (fingerprint " + then +
                        " recorded in " + record_path + ", " + now + " now); put the original back, or start a new run");
    }
  }
}

}  // namespace

RunDirectory RunDirectory::Open(const std::string& path, const YAML::Node& config, bool resume,
                                const std::vector<RunInput>& inputs) {
  std::error_code ec;
  const std::string config_path = path + "/config.yaml";
  const std::string inputs_path = path + "/inputs.yaml";
  bool record_inputs = true;
  if (resume && !fs::is_regular_file(config_path, ec)) {
    throw ConfigError(path + ": --resume needs an existing run folder with config.yaml");
  }
  CreateOutputFolder(path);
  CreateOutputFolder(path + "/checkpoints");
  FolderLock lock(path);
  const std::string latest = prefmarl::LatestCheckpoint(path);
  if (fs::exists(config_path, ec) && latest.empty() && !HasMetricRows(path + "/metrics.csv")) {
    Log().info("{}: no checkpoint yet, so the run starts from the beginning", path);
  } else if (resume) {
    // Everything but the budget must match; a larger total_env_steps extends the run.
    std::vector<std::string> differing;
    DifferingKeys(LoadYamlFile(config_path), config, "", differing);
    differing.erase(std::remove_if(differing.begin(), differing.end(),
                                   [](const std::string& key) { return key.rfind("total_env_steps ", 0) == 0; }),
                    differing.end());
    if (!differing.empty()) {
      std::string keys;
      for (const auto& key : differing) keys += (keys.empty() ? "" : "; ") + key;
      throw ConfigError(config_path + ": the resumed run's configuration differs from the saved one in " + keys +
                        "; only total_env_steps may change (resume with the saved values, or start a new run)");
    }
    const int64_t done = CheckpointSteps(latest);
    const YAML::Node total = config["total_env_steps"];
    if (total.IsDefined() && total.IsScalar() && total.as<int64_t>(0) < done) {
      throw ConfigError(path + ": total_env_steps " + total.Scalar() + " is below the " + std::to_string(done) +
                        " env steps the run has already trained (" + latest + "); give at least " +
                        std::to_string(done) + " to resume it");
    }
    if (fs::exists(inputs_path, ec)) {
      CheckInputs(path, inputs_path, inputs);
      record_inputs = false;
    } else {
      Log().warn("{}: no record of the files the run started from (a run from before they were recorded), so they "
                 "cannot be checked; recording them now in {}",
                 path, inputs_path);
    }
  } else if (fs::exists(config_path, ec)) {
    throw ConfigError(path + ": a run already exists there; pass --resume to continue it or choose another name");
  }
  if (record_inputs) SaveYamlFile(InputRecord(inputs), inputs_path);
  RemoveLeftoverTemporaries(path);
  RemoveLeftoverTemporaries(path + "/checkpoints");
  SaveYamlFile(config, config_path);
  AddLogFile(path + "/log.txt");
  return RunDirectory(path, std::move(lock));
}

std::string CheckpointPath(const std::string& run_dir, int64_t env_steps) {
  char name[64];
  std::snprintf(name, sizeof(name), "/checkpoints/step_%012lld.h5", static_cast<long long>(env_steps));
  return run_dir + name;
}

int64_t CheckpointSteps(const std::string& checkpoint_path) {
  const std::string name = fs::path(checkpoint_path).filename().string();
  constexpr std::size_t kPrefix = 5, kSuffix = 3;  // "step_", ".h5"
  if (name.size() <= kPrefix + kSuffix || name.rfind("step_", 0) != 0 || fs::path(name).extension() != ".h5") return -1;
  const std::string digits = name.substr(kPrefix, name.size() - kPrefix - kSuffix);
  if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 18) return -1;
  return std::stoll(digits);
}

std::vector<std::string> Checkpoints(const std::string& run_dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir + "/checkpoints", ec)) {
    if (CheckpointSteps(entry.path().string()) >= 0) found.push_back(entry.path().string());
  }
  std::sort(found.begin(), found.end());  // fixed-width step numbers sort numerically
  return found;
}

std::string LatestCheckpoint(const std::string& run_dir) {
  const std::vector<std::string> found = Checkpoints(run_dir);
  return found.empty() ? "" : found.back();
}

int PruneCheckpoints(const std::string& run_dir, int64_t keep) {
  if (keep <= 0) return 0;
  const std::vector<std::string> found = Checkpoints(run_dir);
  int removed = 0;
  for (std::size_t i = 0; i + static_cast<std::size_t>(keep) < found.size(); ++i) {
    std::error_code ec;
    if (fs::remove(found[i], ec)) ++removed;
  }
  return removed;
}

MetricsCsv::MetricsCsv(const std::string& path, std::vector<std::string> columns, bool resume, int64_t resume_step)
    : path_(path), columns_(std::move(columns)) {
  std::string kept;
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  if (resume) {
    std::ifstream in(path);
    if (!in) throw FileError(path + ": cannot resume: the file is missing or unreadable");
    std::string line;
    if (!std::getline(in, line) || line != header) {
      throw FileError(path + ": cannot resume: its header differs from " + header);
    }
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const double step = std::stod(line.substr(0, line.find(',')));
      if (step <= static_cast<double>(resume_step)) kept += line + "\n";
    }
  }
  WriteFileAtomically(path, header + "\n" + kept);
  out_.open(path, std::ios::app);
  if (!out_) throw FileError(path + ": cannot open for appending");
}

void MetricsCsv::Write(const std::vector<double>& values) {
  if (values.size() != columns_.size()) {
    throw Error(path_ + ": a row of " + std::to_string(values.size()) + " values for " +
                std::to_string(columns_.size()) + " columns");
  }
  std::ostringstream row;
  row.precision(9);
  for (std::size_t i = 0; i < values.size(); ++i) row << (i ? "," : "") << values[i];
  out_ << row.str() << "\n";
  out_.flush();
  // A row that did not reach the file (a full disk) ends the run, not its record.
  if (!out_) throw FileError(path_ + ": write failed: " + std::strerror(errno));
}

}  // namespace prefmarl
