// What `prefmarl label`, `evaluate` and `import-labels` share: evaluators made from names plus
// `--set <evaluator>.<key>=<value>` overrides, and labelling every episode of a dataset.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "prefmarl/episode_io.hpp"
#include "prefmarl/evaluator.hpp"
#include "prefmarl/labels.hpp"

namespace prefmarl::cli {

// Creates evaluator `name` with the overrides addressed to it ("crossing.crossing_window=12");
// an override naming an evaluator that is not in `all_names` is refused.
std::shared_ptr<Evaluator> MakeEvaluator(const std::string& name, const std::vector<std::string>& overrides,
                                         const std::vector<std::string>& all_names);

// For each evaluator, one label record per episode of `reader` in file order, each naming the
// dataset (its fingerprint); every episode is read once, however many evaluators judge it
// (reading dominates the cost).
std::vector<std::vector<LabelRecord>> LabelDataset(const EpisodeReader& reader,
                                                   const std::vector<std::shared_ptr<Evaluator>>& evaluators);

// Episode id -> number of pursuers, for validating imported labels.
std::map<int64_t, int> DatasetShape(const EpisodeReader& reader);

}  // namespace prefmarl::cli
