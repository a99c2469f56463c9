// Scoring a policy: task performance (success rate over a fixed set of seeded episodes, with a
// 95 % interval) and preference satisfaction under each named criterion (share of learning agents
// labelled good, mean over episodes, with a 95 % interval). What `prefmarl evaluate --policy`,
// the end of `prefmarl train` and the experiment apps report.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prefmarl/core/collect.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/feedback.hpp"

namespace prefmarl {

struct PolicyEvaluationOptions {
  int64_t episodes = 1000;
  uint64_t seed = 0;
  // Most likely actions (the default for reported figures) instead of sampled ones.
  bool greedy = true;
  std::vector<std::shared_ptr<Evaluator>> evaluators;
  std::function<void(const CollectProgress&)> progress;
};

struct CriterionResult {
  std::string evaluator;
  SatisfactionStats stats;
};

struct PolicyEvaluation {
  bool greedy = true;
  uint64_t seed = 0;
  CollectSummary outcome;
  std::vector<CriterionResult> criteria;
  // "success 91.3 % [89.6, 93.0] over 1000 episodes (greedy); in_circle 70.1 % [...]; ..."
  std::string BriefReport() const;
  nlohmann::ordered_json ToJson() const;
};

// Plays options.episodes episodes (episode k from DeriveSeed(seed, k)) and labels each with every
// evaluator as it finishes (records are not kept).
PolicyEvaluation EvaluatePolicy(Environment& env, Policy& policy, const PolicyEvaluationOptions& options);

}  // namespace prefmarl
