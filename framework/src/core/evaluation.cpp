#include "prefmarl/core/evaluation.hpp"

#include <cmath>
#include <cstdio>

namespace prefmarl {
namespace {

std::string Percent(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", 100.0 * v);
  return text;
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

std::string PolicyEvaluation::BriefReport() const {
  const double p = outcome.SuccessRate(), h = outcome.SuccessCiHalfWidth();
  std::string text = "success " + Percent(p) + " % [" + Percent(std::max(0.0, p - h)) + ", " +
                     Percent(std::min(1.0, p + h)) + "] over " + std::to_string(outcome.episodes) + " episodes (" +
                     (greedy ? "greedy" : "sampled") + ")";
  for (const auto& c : criteria) {
    text += "; " + c.evaluator + " " + Percent(c.stats.satisfaction) + " % " + c.stats.IntervalText();
  }
  return text;
}

nlohmann::ordered_json PolicyEvaluation::ToJson() const {
  nlohmann::ordered_json out;
  out["actions"] = greedy ? "greedy" : "sampled";
  out["seed"] = seed;
  out["episodes"] = outcome.episodes;
  out["success_rate"] = outcome.SuccessRate();
  const double h = outcome.SuccessCiHalfWidth();
  out["success_ci95"] = {NumberOrNull(std::max(0.0, outcome.SuccessRate() - h)),
                         NumberOrNull(std::min(1.0, outcome.SuccessRate() + h))};
  out["mean_length"] = outcome.episodes ? static_cast<double>(outcome.env_steps) / outcome.episodes : 0.0;
  out["mean_return"] = outcome.mean_return;
  out["criteria"] = nlohmann::ordered_json::array();
  for (const auto& c : criteria) {
    nlohmann::ordered_json r;
    r["evaluator"] = c.evaluator;
    r.update(c.stats.ToJson());
    out["criteria"].push_back(r);
  }
  return out;
}

PolicyEvaluation EvaluatePolicy(Environment& env, Policy& policy, const PolicyEvaluationOptions& options) {
  PolicyEvaluation result;
  result.greedy = options.greedy;
  result.seed = options.seed;
  std::vector<std::vector<LabelRecord>> labels(options.evaluators.size());
  CollectOptions collect;
  collect.episodes = options.episodes;
  collect.seed = options.seed;
  collect.greedy = options.greedy;
  collect.with_observations = false;
  collect.progress = options.progress;
  std::function<void(EpisodeRecord&&)> sink;
  if (!options.evaluators.empty()) {
    sink = [&](EpisodeRecord&& record) {
      for (std::size_t i = 0; i < options.evaluators.size(); ++i) {
        labels[i].push_back(options.evaluators[i]->Evaluate(record));
      }
    };
  }
  result.outcome = CollectEpisodes(env, policy, collect, sink);
  for (std::size_t i = 0; i < options.evaluators.size(); ++i) {
    result.criteria.push_back({options.evaluators[i]->ComponentName(), SummarizeSatisfaction(labels[i])});
  }
  return result;
}

}  // namespace prefmarl
