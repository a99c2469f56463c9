#include "prefmarl/run.hpp"

#include <algorithm>
#include <map>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "prefmarl/config.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/logging.hpp"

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
}  // namespace

RunDirectory RunDirectory::Open(const std::string& path, const YAML::Node& config, bool resume) {
  std::error_code ec;
  const std::string config_path = path + "/config.yaml";
  if (resume) {
    if (!fs::is_regular_file(config_path, ec)) {
      throw ConfigError(path + ": --resume needs an existing run folder with config.yaml");
    }
    // Everything but the budget must match; a larger total_env_steps extends the run.
    YAML::Node saved = YAML::Clone(LoadYamlFile(config_path));
    YAML::Node given = YAML::Clone(config);
    saved.remove("total_env_steps");
    given.remove("total_env_steps");
    if (CanonicalText(saved) != CanonicalText(given)) {
      throw ConfigError(config_path + ": the resumed run's configuration differs from the saved one (only "
                        "total_env_steps may change); resume with the same config, or start a new run");
    }
    SaveYamlFile(config, config_path);
  } else {
    if (fs::exists(config_path, ec)) {
      throw ConfigError(path + ": a run already exists there; pass --resume to continue it or choose another name");
    }
    fs::create_directories(path + "/checkpoints", ec);
    if (ec) throw FileError(path + ": cannot create the run folder: " + ec.message());
    SaveYamlFile(config, config_path);
  }
  fs::create_directories(path + "/checkpoints", ec);
  AddLogFile(path + "/log.txt");
  return RunDirectory(path);
}

std::string CheckpointPath(const std::string& run_dir, int64_t env_steps) {
  char name[64];
  std::snprintf(name, sizeof(name), "/checkpoints/step_%012lld.h5", static_cast<long long>(env_steps));
  return run_dir + name;
}

std::string LatestCheckpoint(const std::string& run_dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir + "/checkpoints", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("step_", 0) == 0 && entry.path().extension() == ".h5") found.push_back(entry.path().string());
  }
  if (found.empty()) return "";
  std::sort(found.begin(), found.end());  // fixed-width step numbers sort numerically
  return found.back();
}

MetricsCsv::MetricsCsv(const std::string& path, std::vector<std::string> columns, bool resume, int64_t resume_step)
    : path_(path), columns_(std::move(columns)) {
  std::string kept;
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  if (resume) {
    std::ifstream in(path);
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
}

}  // namespace prefmarl
