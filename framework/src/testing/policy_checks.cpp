// The Policy and Algorithm suites (conformance.hpp).
#include "check_list.hpp"
#include "prefmarl/core/algorithm.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

namespace {

// The parameters a policy is checked with: its defaults, and the environment's sizes for the
// int parameters obs_size / num_actions it declares (a network policy's sizes).
YAML::Node PolicyParams(const Registry& registry, const std::string& name, const EnvironmentSpec& spec) {
  YAML::Node params(YAML::NodeType::Map);
  for (const ParamSpec& p : registry.Find(Policy::kInterfaceName, name).params) {
    if (p.type != ParamType::kInt) continue;
    if (p.name == "obs_size") params[p.name] = spec.obs_size;
    if (p.name == "num_actions") params[p.name] = spec.num_actions;
  }
  return params;
}

// Plays `policy` on `env` until 4 episodes end (at most 3 * max_steps steps), failing at the
// first action outside [0, num_actions) of an alive agent or not -1 for a dead one.
void RequireValidActions(Policy& policy, Environment& env) {
  const EnvironmentSpec& s = env.Spec();
  std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning);
  env.Reset(17);
  int episodes = 0;
  for (int t = 0; t < 3 * s.max_steps && episodes < 4; ++t) {
    for (bool greedy : {false, true}) {
      std::fill(actions.begin(), actions.end(), -2);
      policy.Act(env, greedy, actions);
      for (std::size_t k = 0; k < actions.size(); ++k) {
        const bool alive = env.Alive()[k] != 0;
        const bool valid = alive ? actions[k] >= 0 && actions[k] < s.num_actions : actions[k] == -1;
        if (!valid) {
          Fail("step " + std::to_string(t + 1) + ", game " + std::to_string(k / s.num_learning) + ", agent " +
               std::to_string(k % s.num_learning) + (alive ? " (alive)" : " (dead)") + (greedy ? ", greedy" : "") +
               ": action " + std::to_string(actions[k]) + ", expected " +
               (alive ? "0.." + std::to_string(s.num_actions - 1) : std::string("-1")));
        }
      }
    }
    env.Step(actions);
    for (int e = 0; e < s.num_envs; ++e) episodes += env.EpisodeDone()[e];
  }
}

std::vector<int32_t> GreedyActions(Policy& policy, Environment& env) {
  std::vector<int32_t> actions(static_cast<std::size_t>(env.Spec().num_envs) * env.Spec().num_learning);
  env.Reset(29);
  policy.Act(env, true, actions);
  return actions;
}

}  // namespace

std::vector<CheckResult> CheckPolicy(const Registry& registry, const std::string& name, const std::string& environment) {
  conformance::CheckList checks;
  const auto env = CreateEnvironment(registry, environment, YAML::Node(), {3, 1});
  std::shared_ptr<Policy> policy;
  checks.Run("creates_with_defaults", [&] { policy = registry.Create<Policy>(name, PolicyParams(registry, name, env->Spec())); });
  if (!policy) return checks.Take();
  checks.Run("valid_actions", [&] { RequireValidActions(*policy, *env); });
  return checks.Take();
}

std::vector<CheckResult> CheckAlgorithm(const Registry& registry, const std::string& name, const std::string& environment) {
  conformance::CheckList checks;
  const auto env = CreateEnvironment(registry, environment, YAML::Node(), {2, 1});
  std::shared_ptr<Algorithm> algorithm;
  checks.Run("creates_with_defaults", [&] { algorithm = registry.Create<Algorithm>(name); });
  if (!algorithm) return checks.Take();
  bool trained = false;
  checks.Run("policy_after_zero_steps_acts_validly", [&] {
    TrainOptions options;
    options.total_env_steps = 0;
    const TrainSummary summary = algorithm->Train(*env, options);
    Require(summary.env_steps == 0, "Train() for 0 steps reports " + std::to_string(summary.env_steps));
    const auto policy = algorithm->CurrentPolicy();
    Require(policy != nullptr, "CurrentPolicy() is null after Train()");
    RequireValidActions(*policy, *env);
    trained = true;
  });
  if (!trained) return checks.Take();
  checks.Run("checkpoint_round_trip", [&] {
    conformance::ScratchFile checkpoint("checkpoint.h5");
    algorithm->SaveCheckpoint(checkpoint.Path());
    const auto loaded = registry.Create<Algorithm>(name);
    loaded->LoadCheckpoint(checkpoint.Path());
    Require(GreedyActions(*loaded->CurrentPolicy(), *env) == GreedyActions(*algorithm->CurrentPolicy(), *env),
            "the policy of a loaded checkpoint acts otherwise than the one saved");
  });
  return checks.Take();
}

}  // namespace prefmarl
