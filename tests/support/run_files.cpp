#include "support/run_files.hpp"

#include <fstream>
#include <sstream>

#include "prefmarl/core/hdf5.hpp"

namespace prefmarl::testing {

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> DeterministicMetrics(const std::string& path) {
  std::vector<std::string> out;
  for (const auto& line : Lines(path)) {
    std::stringstream cells(line);
    std::string cell, kept;
    int column = 0;
    while (std::getline(cells, cell, ',')) {
      // Columns 2 (steps_per_s) and 15.. (step_s, inference_s, reward_hook_s, update_s) are timings.
      if (column != 2 && column < 15) kept += cell + ",";
      ++column;
    }
    out.push_back(kept);
  }
  return out;
}

std::map<std::string, std::vector<float>> PolicyWeights(const std::string& path) {
  std::map<std::string, std::vector<float>> weights;
  const auto file = h5::File::OpenReadOnly(path);
  for (const std::string net : {"actor", "critic"}) {
    const auto group = file.Root().OpenGroup("policy").OpenGroup(net);
    for (const auto& name : group.Children()) weights[net + "/" + name] = group.Read<float>(name);
  }
  return weights;
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::map<std::string, bool> StagesRan(const std::string& dir) {
  std::map<std::string, bool> ran;
  const nlohmann::json results = ReadJson(dir + "/results.json");
  for (const auto& s : results["stages"]) ran[s["stage"].get<std::string>()] = s["ran"].get<bool>();
  return ran;
}

std::map<std::string, nlohmann::json> SweepRows(const std::string& dir) {
  std::map<std::string, nlohmann::json> rows;
  const nlohmann::json summary = ReadJson(dir + "/summary.json");
  for (const auto& run : summary["runs"]) rows[run["name"].get<std::string>()] = run;
  return rows;
}

}  // namespace prefmarl::testing
