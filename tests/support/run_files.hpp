// Reading what a training run wrote, for tests that compare two runs.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace prefmarl::testing {

// The lines of a text file.
std::vector<std::string> Lines(const std::string& path);
// metrics.csv rows without the wall-clock columns (which differ between any two runs).
std::vector<std::string> DeterministicMetrics(const std::string& path);
// Every weight of a policy file (`/policy/actor/*`, `/policy/critic/*`), by name.
std::map<std::string, std::vector<float>> PolicyWeights(const std::string& path);
// A JSON file (evaluation.json, results.json, a stage record).
nlohmann::json ReadJson(const std::string& path);
// Stage -> whether the invocation of `prefmarl reproduce` that wrote `dir`/results.json ran it
// (false: skipped, finished earlier).
std::map<std::string, bool> StagesRan(const std::string& dir);
// Run name -> its row of `dir`/summary.json, what `prefmarl sweep` wrote (name, status, rank,
// seconds, settings, figures, ...).
std::map<std::string, nlohmann::json> SweepRows(const std::string& dir);

}  // namespace prefmarl::testing
