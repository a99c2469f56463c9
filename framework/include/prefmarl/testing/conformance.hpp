// The conformance suites: what every component of an interface promises beyond what its checked
// entry points enforce, as plain functions that return named check results. `prefmarl
// check-plugin` runs them on the components of one library; tests/conformance runs them on every
// registered component through the GoogleTest layer of testing.hpp. Part of prefmarl::nn (the
// reward-model suite scores on a tape), so link prefmarl::nn to call them.
//
// A check runs the component and never throws: an exception from the component, or a broken
// promise, becomes a failed CheckResult whose reason names the episode, agent or value. A check
// that needs another component (an environment to play, the built-in `random` policy) takes it
// from the registry and says so when it is missing. A suite stops after a failed check that the
// later ones build on (creating the component, labelling the episodes, configuring the model).
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/registry.hpp"

namespace prefmarl {

class RewardModel;

// The outcome of one check of a suite.
struct CheckResult {
  std::string name;    // snake_case, e.g. "valid_labels"; the same for every component of an interface
  bool passed = false;
  std::string reason;  // one line on what failed; empty when passed
};

// The checks of one component.
struct ComponentChecks {
  std::string interface_name;  // "evaluator", ...
  std::string name;            // its registered name
  std::string source;          // the library that registered it
  std::vector<CheckResult> checks;
  bool Passed() const;
};

bool AllPassed(std::span<const CheckResult> checks);

struct ConformanceOptions {
  // The environment that policies, reward models and algorithms are checked on and that plays
  // the evaluators' recorded episodes; "" = the first environment of the component's own library,
  // else the first registered one.
  std::string environment;
  // Episodes the evaluator and teacher suites label besides ConformanceEpisodes() and those the
  // environment plays (e.g. golden episodes). Not owned; must outlive the call.
  std::span<const EpisodeRecord> extra_episodes;

  // False with a message naming the field and its value when `environment` is set and is not an
  // environment of `registry`.
  bool IsValid(const Registry& registry, std::string* error) const;
};

// ---- One suite per interface (`name` is a component of that interface in `registry`) ----

// Batch parameters declared and honoured; a valid scene independent of the batch; buffer shapes;
// masks (a dead agent observes zeros, earns nothing, stays dead); finite outputs; lengths within
// max_steps; episodes depend only on the seed; records agree with what the agents saw; ResetFromState
// reproduces the game; bad actions refused. Plays the built-in `random` policy.
std::vector<CheckResult> CheckEnvironment(const Registry& registry, const std::string& name);

// Every episode labelled (one label per learning agent, evidence inside the episode: Evaluate()'s
// checks); a poor verdict carries evidence; deterministic; the record round-trips through JSON;
// an inconsistent record and an unknown parameter are refused; a valid overlay. `episodes` are
// the episodes to label (see EvaluatorEpisodes()).
std::vector<CheckResult> CheckEvaluator(const Registry& registry, const std::string& name,
                                        std::span<const EpisodeRecord> episodes);

// Attached in turn to every registered evaluator (at least one), with a few seeds: every episode
// of `episodes` answered at agent level (the record names the episode, the evaluator as
// criterion and a "teacher:..." source; poor verdicts with evidence inside the episode) and every
// pair at team level (a preference between the two episodes asked about); swapping the two
// episodes gives the same answer; the answers are deterministic (again, and from a second object)
// and do not depend on the order of the queries; records round-trip through JSON; an
// inconsistent record and an unknown parameter are refused. `episodes` as for CheckEvaluator,
// renumbered 0, 1, ... by their position (answers depend on the ids, distinct in a dataset).
std::vector<CheckResult> CheckTeacher(const Registry& registry, const std::string& name,
                                      std::span<const EpisodeRecord> episodes);

// Created with its defaults (and, where it declares int parameters obs_size / num_actions, the
// environment's sizes); acts on every alive agent within the action set and -1 for the others,
// over whole episodes of `environment`.
std::vector<CheckResult> CheckPolicy(const Registry& registry, const std::string& name, const std::string& environment);

// One finite score per agent independent of the batch, not constant; online rewards equal offline
// scores, one per agent on the step its trajectory ends; a saved model scores the same after
// loading; a batch of another shape and an empty batch are refused. Plays `environment`. The
// model is created with `params` (its defaults where null or missing), so that parts a parameter
// switches on are checked too. Online rewards may differ from offline scores by
// `online_tolerance`: more than float rounding only for a parameter that makes the online pass an
// approximation (gnn_gru's online_precision bf16).
std::vector<CheckResult> CheckRewardModel(const Registry& registry, const std::string& name,
                                          const std::string& environment, const YAML::Node& params = YAML::Node(),
                                          float online_tolerance = 1e-5f);
// The same suite on the models `make` creates (a new, unconfigured one on each call), for a reward
// model the registry does not make by name: an ensemble (reward_ensemble.hpp).
std::vector<CheckResult> CheckRewardModel(const Registry& registry,
                                          const std::function<std::shared_ptr<RewardModel>()>& make,
                                          const std::string& environment, float online_tolerance = 1e-5f);

// Train() for 0 steps builds a policy that acts validly on `environment`; a checkpoint loaded into
// a fresh algorithm gives the same greedy actions.
std::vector<CheckResult> CheckAlgorithm(const Registry& registry, const std::string& name, const std::string& environment);

// Created with its defaults, MinimumMembers() in 1..16; on pools built here (ids that are not
// positions, random rewards) at both levels: a full batch of valid queries (Select()'s checks of
// the plugin's answer: unlabelled episodes, unasked distinct pairs), with MinimumMembers() members
// too; the same batch again from the same seed and from a second object; a batch larger than
// what is left gives all of it, a pool with nothing left none; refuses wrong sizes, too few
// members, an asked pair outside the pool, a repeated id, a NaN reward and a batch of 0 with a
// one-line ConfigError, and an unknown parameter. Needs no environment.
std::vector<CheckResult> CheckQuerySelector(const Registry& registry, const std::string& name);

// ---- Episodes for the evaluator suite ----

// Hand-built edge cases (episode_builder.hpp) on `declaration`'s state fields, pair flags and
// event kinds: no step at all; more learning agents than others and fewer; every pair flag set
// over a few steps; for each event kind, one to a learning agent and one to another agent that
// end them; agents dead from the first step. Ids 0, 1, 2, ...
std::vector<EpisodeRecord> ConformanceEpisodes(const EnvironmentSpec& declaration = {});

// ConformanceEpisodes() on `environment`'s declaration, then a few whole episodes of it played by
// the `random` policy, with ids that follow; with `environment` "" the edge cases of an
// environment that declares nothing.
std::vector<EpisodeRecord> EvaluatorEpisodes(const Registry& registry, const std::string& environment);

// ---- Whole components and libraries ----

// The suite of `info`'s interface, on the environment options.environment or the first
// registered one. Invalid options (IsValid) fail the one check "suite_setup" with the message.
ComponentChecks CheckComponent(const Registry& registry, const ComponentInfo& info, const ConformanceOptions& options = {});

// Loads the plugin library `path` into `registry` (LoadPlugin: PluginError when it does not
// load) and checks every component it registered, in the registry's order. A library already
// loaded into `registry` is checked as it is.
std::vector<ComponentChecks> CheckPluginLibrary(const std::string& path, Registry& registry,
                                                const ConformanceOptions& options = {});

}  // namespace prefmarl
