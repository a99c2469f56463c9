// The active-learning stage (`prefmarl active-learn`, bench_feedback_efficiency): rounds of
// select -> label by a teacher -> refit -> score, on a pool of unlabelled episodes, counting the
// queries a person would answer (docs/feedback_efficiency.md, "Active learning").
//
//   ActiveLearnOptions options;          // pool, held-out set, teacher, selector, model, budget
//   const ActiveLearnSummary summary = ActiveLearnStage(options);
//
// A query is what a person is shown once: at agent level one episode (all its learning agents judged),
// at team level one pair of episodes. The pool and the held-out set are encoded once; each round
// trains on every label so far (a validation part carved from them for early stopping) and scores
// on every pair of the held-out set, labelled by the clean evaluator. Every random choice is a
// function of (seed, round), so a run resumed after its last finished round continues to the
// same curve as a run never stopped.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "prefmarl/core/registry.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {

struct ActiveLearnOptions {
  std::string pool_path;     // episodes the queries are drawn from (HDF5)
  std::string heldout_path;  // episodes scored after every round (HDF5), none of them in the pool
  std::string evaluator;     // the criterion: the teacher's truth and the held-out labels
  std::string teacher = "oracle";     // Teacher component (teacher.hpp), attached to the evaluator
  YAML::Node teacher_params;          // its parameters (a mapping; may be empty)
  std::string selector = "uniform";   // QuerySelector component (query_selector.hpp)
  YAML::Node selector_params;
  // Members of the reward-model ensemble each round fits (RewardEnsemble for K > 1): what
  // disagreement-based selectors measure. Costs K fits per round.
  int ensemble = 1;
  std::string model;         // reward-model component name
  YAML::Node model_params;   // its parameters (a mapping; may be empty)
  std::string level;         // "" = the model's feedback_level; else "agent" or "team"
  int64_t initial = 0;       // queries of round 0, drawn uniformly (no model exists yet)
  int64_t batch = 0;         // queries per later round (the least, with growth)
  // 0: every later round asks `batch` queries. > 1: a round asks max(batch, ceil((growth - 1) x
  // queries so far)), so the labelled count grows geometrically and a long curve needs few rounds.
  double growth = 0.0;
  int64_t budget = 0;        // queries in all; the last round asks what is left
  bool warm_start = false;   // refit from the previous round's weights instead of from scratch
  uint64_t seed = 1;         // seeds selection, teacher, carve-out, batch order and weights per round
  RewardTrainingOptions training;
  // Run folder (RunDirectory): config.yaml, inputs.yaml, log.txt, rounds.csv, state.json,
  // labels/round_NNN.jsonl, checkpoints/step_<queries>.h5, curve.svg, reward_model.h5,
  // summary.json, report.md (written last: a finished run).
  std::string out_dir;
  bool resume = false;  // continue the unfinished run of out_dir after its last finished round
  // Stop (as a kill would) once this many rounds are finished in this invocation (0 = never): how
  // tests stop a run between rounds.
  int stop_after_rounds = 0;

  // False with a message naming the field, its value and the constraint.
  // Where the components come from (not owned; null = LoadedRegistry(), the built-in components
  // and every plugin found).
  Registry* registry = nullptr;

  bool IsValid(std::string* error) const;
};

// One finished round: what rounds.csv holds.
struct ActiveLearnRound {
  int round = 0;
  int64_t queries = 0;   // asked so far (answered or not)
  int64_t verdicts = 0;  // agent level: agent verdicts so far; team level: preferences so far
  int64_t skipped = 0;   // queries so far the teacher gave no answer to
  int64_t equal = 0;     // team level: "about the same" answers so far (no preference)
  int64_t pairs = 0;     // training + validation pairs of the round's fit
  double accuracy = 0.0, nll = 0.0;  // on the held-out pairs of the round's level
  double agent_accuracy = 0.0;       // on the held-out agent-level pairs (= accuracy at agent level)
  int epochs = 0;
  double select_seconds = 0.0, label_seconds = 0.0, fit_seconds = 0.0, score_seconds = 0.0, round_seconds = 0.0;
  nlohmann::ordered_json ToJson() const;
  static ActiveLearnRound FromJson(const nlohmann::ordered_json& j);
};

struct ActiveLearnSummary {
  std::vector<ActiveLearnRound> rounds;  // every finished round of the run, resumed ones included
  bool finished = false;                 // the budget was spent (report.md written)
  std::string criterion;
  std::string model_path;  // the last round's model
  int64_t heldout_pairs = 0;
  std::string BriefReport() const;
};

// Validates everything (options, files, component names, that the held-out set shares no episode
// with the pool, that the model can read the pool, CheckOutputFolder) before it creates out_dir,
// then runs the rounds. ConfigError / FileError, one line naming the problem, for bad input.
ActiveLearnSummary ActiveLearnStage(const ActiveLearnOptions& options);

}  // namespace prefmarl
