// The labelling stage: every episode of a dataset judged by one or more evaluators (by name, with
// `<evaluator>.<parameter>=<value>` overrides), or by a simulated teacher on each of them
// (teacher.hpp), one label file per criterion.
//
//   LabelingOptions options;
//   options.episodes_path = "data/episodes.h5";
//   options.evaluators = {"in_circle", "crossing"};
//   options.out_paths = {"data/in_circle.jsonl", "data/crossing.jsonl"};
//   const LabelingSummary summary = LabelDatasetStage(options);  // `prefmarl label`, reproduce, benchmarks
//
// Labels from a person go through `prefmarl label-server` or `import-labels` instead (label_io.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/core/teacher.hpp"

namespace prefmarl {

// The parameters of component `name` among `overrides` ("crossing.crossing_window=12" sets
// crossing's crossing_window), as the mapping the registry creates it with. Every override must
// name one of `all_names` (the components of the same command), else ConfigError naming the
// override and those names.
YAML::Node ParamsFromOverrides(const std::string& name, const std::vector<std::string>& overrides,
                               const std::vector<std::string>& all_names);

// Creates evaluator `name` through the loaded registry with the overrides addressed to it
// ("crossing.crossing_window=12" sets crossing's crossing_window). Every override must name one
// of `all_names` (the evaluators of the same command), else ConfigError naming the override and
// those evaluators; the evaluator itself refuses unknown parameters, naming the valid ones.
std::shared_ptr<Evaluator> CreateEvaluator(const Registry& registry, const std::string& name,
                                           const std::vector<std::string>& overrides,
                                           const std::vector<std::string>& all_names);

// For each evaluator, one label record per episode of `reader` in file order, each naming the
// dataset (its fingerprint); every episode is read once, however many evaluators judge it
// (reading dominates the cost). Nothing is written.
std::vector<std::vector<LabelRecord>> LabelEpisodes(const EpisodeReader& reader,
                                                    const std::vector<std::shared_ptr<Evaluator>>& evaluators);
// The same through teachers (each attached to its evaluator), asked with `seed`: one record per
// episode the teacher answers; the episodes it skips have none.
std::vector<std::vector<LabelRecord>> LabelEpisodes(const EpisodeReader& reader,
                                                    const std::vector<std::shared_ptr<Teacher>>& teachers, uint64_t seed);

// Episode id -> number of learning agents of every episode of `reader`, for validating imported labels.
std::map<int64_t, int> LearningAgentsByEpisode(const EpisodeReader& reader);

struct LabelingOptions {
  // Episode dataset (HDF5, written by rollout / collect) whose every episode is labelled.
  std::string episodes_path;
  // Evaluator names, e.g. {"in_circle", "crossing"}: at least one, none twice.
  std::vector<std::string> evaluators;
  // `<evaluator>.<parameter>=<value>`, each addressed to one of `evaluators`.
  std::vector<std::string> overrides;
  // The label file (JSON Lines) of evaluators[k] is out_paths[k]: one per evaluator, all
  // different, none the episode file. Each is written whole or not at all (temporary file, then
  // rename), after every episode has been judged; an existing label file is replaced.
  std::vector<std::string> out_paths;
  // Label noise p in [0, 1]: flips round(p N) of the N agent labels of the training split
  // (feedback.hpp, FlipAgentLabels) in every file, with `noise_seed`; 0 writes the clean labels.
  double noise = 0.0;
  uint64_t noise_seed = 0;
  // A teacher (teacher.hpp) that answers instead of each evaluator, attached to it, with
  // noise_seed as the seed of its answers; `<teacher>.<parameter>=<value>` overrides set its
  // parameters. Empty: the evaluators' verdicts. Not with noise, and not named like an evaluator.
  std::string teacher;
  // Where the evaluators and the teacher come from (not owned; null = LoadedRegistry(), the built-in components
  // and every plugin found).
  Registry* registry = nullptr;

  // False with a message naming the field, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

// What one criterion's labels hold.
struct CriterionLabeling {
  std::string criterion;  // the evaluator's name
  std::string out_path;
  std::size_t records = 0;          // episodes labelled (one record each)
  SatisfactionStats clean;          // of the labels before noise (the teacher's answers with a teacher)
  std::size_t flipped = 0;          // agent labels flipped by the noise
  std::size_t skipped = 0;          // episodes the teacher left unanswered (no record)
  YAML::Node params;                // the evaluator's resolved parameters
  // Share of learning agents labelled good over all episodes (clean labels), 0 for none.
  double GoodShare() const;
};

struct LabelingSummary {
  std::string episodes_path;
  std::string dataset;  // the episode file's fingerprint, which every record carries
  int64_t episodes = 0;
  std::size_t train_episodes = 0;  // episodes of the training split (the only ones noise touches)
  double noise = 0.0;
  std::string teacher;  // the teacher's source ("teacher:mistake(p=0.1)"), empty without one
  std::vector<CriterionLabeling> criteria;  // in the order of LabelingOptions::evaluators
  double seconds = 0.0;                     // wall time of the stage

  // One line per criterion: "in_circle: satisfaction 61.2 % [...] ...; wrote FILE (N records)",
  // with the noise line first when there is noise, the teacher's line when there is a teacher.
  std::string BriefReport() const;
  nlohmann::ordered_json ToJson() const;
};

// Checks the options and the outputs (CheckOutputFile: none may be an input or a file of another
// kind) and creates the evaluators before reading anything; then labels every episode and writes
// the label files. Throws ConfigError / FileError with one line naming the problem; a problem
// found before the writing (bad options, outputs, evaluators, dataset or episode) leaves every
// label file as it was.
LabelingSummary LabelDatasetStage(const LabelingOptions& options);

}  // namespace prefmarl
