// Reader for the golden episodes of shared/spec/golden (copied to tests/data/golden): each
// episode as an EpisodeRecord plus what only the golden file has (verdicts, its parameters).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/episode.hpp"

namespace prefmarl::testing {

struct GoldenEpisode {
  std::string label;
  EpisodeRecord record;        // observations are empty (the golden file has none)
  YAML::Node params;           // the game parameters, as a YAML mapping
  std::map<std::string, std::vector<std::string>> verdicts;  // criterion -> "good"/"poor" per pursuer
};

// Path of tests/data/golden/episodes_v1.json.
std::string GoldenPath();
// All episodes of the golden file (parsed once, cached).
const std::vector<GoldenEpisode>& GoldenEpisodes();
// Their records alone, in file order (ids 0, 1, ...).
std::vector<EpisodeRecord> GoldenRecords();

}  // namespace prefmarl::testing
