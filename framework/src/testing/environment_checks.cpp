// The Environment suite (conformance.hpp), OpenSpiel's basic_tests in spirit.
#include <algorithm>
#include <cmath>

#include "check_list.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

namespace {

std::string Text(const std::string& what, std::size_t got, std::size_t expected) {
  return what + " has " + std::to_string(got) + " entries, expected " + std::to_string(expected);
}

}  // namespace

std::vector<CheckResult> CheckEnvironment(const Registry& registry, const std::string& name) {
  auto make = [&](int num_envs, int threads) { return CreateEnvironment(registry, name, YAML::Node(), {num_envs, threads}); };
  conformance::CheckList checks;

  checks.Run("declares_batch_parameters", [&] {
    const ComponentInfo& info = registry.Find(Environment::kInterfaceName, name);
    for (const ParamSpec& batch : EnvironmentBatch::Specs()) {
      const bool declared = std::any_of(info.params.begin(), info.params.end(),
                                        [&](const ParamSpec& p) { return p.name == batch.name && p.type == batch.type; });
      Require(declared, "the batch parameter '" + batch.name + "' is not declared (append EnvironmentBatch::Specs())");
    }
    const auto env = make(3, 2);
    Require(env->Spec().num_envs == 3, "asked for 3 games, Spec().num_envs is " + std::to_string(env->Spec().num_envs));
    const EnvironmentBatch batch = EnvironmentBatch::FromParams(env->ResolvedParams());
    Require(batch.num_envs == 3 && batch.num_threads == 2, "the resolved parameters do not hold the batch asked for");
    conformance::RequireThrows<ConfigError>([&] { make(0, 1); }, "a batch of 0 games");
  });

  checks.Run("scene_independent_of_batch", [&] {
    const Scene one = make(1, 1)->StaticScene();  // validated by StaticScene()
    const Scene many = make(4, 2)->StaticScene();
    Require(one.size() == many.size(), "the scene has " + std::to_string(one.size()) + " shapes with 1 game and " +
                                           std::to_string(many.size()) + " with 4");
    for (std::size_t k = 0; k < one.size(); ++k) {
      Require(one[k].ToJson() == many[k].ToJson(), "scene shape " + std::to_string(k) + " depends on the batch");
    }
  });

  checks.Run("buffer_shapes", [&] {
    auto env = make(3, 1);
    const auto& s = env->Spec();
    Require(s.num_envs == 3 && s.num_learning > 0 && s.num_agents >= s.num_learning && s.obs_size > 0 &&
                s.num_actions > 0 && s.max_steps > 0,
            "Spec() needs num_learning > 0, num_agents >= num_learning, obs_size, num_actions, max_steps > 0");
    const std::size_t agents = static_cast<std::size_t>(s.num_envs) * s.num_learning;
    const std::size_t games = static_cast<std::size_t>(s.num_envs);
    env->Reset(1);
    Require(env->Observations().size() == agents * s.obs_size, Text("Observations()", env->Observations().size(), agents * s.obs_size));
    Require(env->FinalObservations().size() == agents * s.obs_size,
            Text("FinalObservations()", env->FinalObservations().size(), agents * s.obs_size));
    Require(env->Rewards().size() == agents, Text("Rewards()", env->Rewards().size(), agents));
    Require(env->Alive().size() == agents, Text("Alive()", env->Alive().size(), agents));
    Require(env->AgentDone().size() == agents, Text("AgentDone()", env->AgentDone().size(), agents));
    Require(env->EpisodeDone().size() == games, Text("EpisodeDone()", env->EpisodeDone().size(), games));
    Require(env->Truncated().size() == games, Text("Truncated()", env->Truncated().size(), games));
    for (int e = 0; e < s.num_envs; ++e) {
      Require(env->State(e).NumAgents() == s.num_agents, "State(" + std::to_string(e) + ") has another number of agents");
    }
  });

  checks.Run("masks_rewards_and_lengths", [&] {
    auto env = make(4, 2);
    const auto& s = env->Spec();
    auto policy = registry.Create<Policy>("random");
    std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning);
    env->Reset(3);
    int episodes = 0;
    for (int t = 0; t < 3 * s.max_steps && episodes < 12; ++t) {
      const std::vector<uint8_t> alive_before(env->Alive().begin(), env->Alive().end());
      policy->Act(*env, false, actions);
      env->Step(actions);
      const std::string at = "step " + std::to_string(t + 1) + ", game ";
      for (int e = 0; e < s.num_envs; ++e) {
        const bool ended = env->EpisodeDone()[e] != 0;
        if (ended) {
          ++episodes;
          const EpisodeSummary& last = env->LastEpisode(e);
          if (last.length > s.max_steps || last.length < 1) Fail(at + std::to_string(e) + ": an episode of " + std::to_string(last.length) + " steps");
          if ((env->Truncated()[e] != 0) != (last.outcome == Outcome::kTimeout && last.length == s.max_steps)) {
            Fail(at + std::to_string(e) + ": Truncated() is set iff an episode times out at max_steps");
          }
        } else if (env->EpisodeStep(e) >= s.max_steps) {
          Fail(at + std::to_string(e) + ": the episode runs past max_steps");
        }
        for (int i = 0; i < s.num_learning; ++i) {
          const std::size_t k = static_cast<std::size_t>(e) * s.num_learning + i;
          const std::string agent = at + std::to_string(e) + ", agent " + std::to_string(i);
          if (!std::isfinite(env->Rewards()[k])) Fail(agent + ": a reward that is not finite");
          if (!alive_before[k]) {
            if (env->Rewards()[k] != 0.0f) Fail(agent + ": a terminated agent earned a reward");
            if (env->AgentDone()[k] != 0) Fail(agent + ": a terminated agent ended again");
            if (!ended && env->Alive()[k] != 0) Fail(agent + ": a terminated agent came back within its episode");
          } else if ((env->AgentDone()[k] != 0) != (ended || !env->Alive()[k])) {
            Fail(agent + ": AgentDone() is set iff the agent died or its episode ended");
          }
          const float* o = env->Observations().data() + k * s.obs_size;
          for (int j = 0; j < s.obs_size; ++j) {
            if (!std::isfinite(o[j])) Fail(agent + ": an observation that is not finite");
            if (!env->Alive()[k] && o[j] != 0.0f) Fail(agent + ": a dead agent observes something");
          }
        }
      }
    }
    Require(episodes >= 4, "only " + std::to_string(episodes) + " episodes ended in " + std::to_string(3 * s.max_steps) +
                               " steps of 4 games");
  });

  checks.Run("depends_only_on_seed", [&] {
    auto one = make(1, 1);
    auto many = make(3, 2);
    auto policy = registry.Create<Policy>("random");
    const int steps = 2 * one->Spec().max_steps;
    const auto a = conformance::PlayRecorded(*one, *policy, 42, steps);
    const auto b = conformance::PlayRecorded(*many, *policy, 42, steps);
    int compared = 0;
    for (const auto& [id, record] : a) {
      const auto it = b.find(id);
      if (it == b.end()) continue;
      const EpisodeRecord& other = it->second;
      ++compared;
      Require(record.seed == other.seed && record.length == other.length && record.outcome == other.outcome &&
                  record.x == other.x && record.field_values == other.field_values && record.action == other.action &&
                  record.reward == other.reward && record.observation == other.observation,
              "episode " + std::to_string(id) + " differs between a batch of 1 game on 1 thread and 3 games on 2");
    }
    Require(compared >= 1, "no episode finished in both batches");
    const auto again = conformance::PlayRecorded(*one, *policy, 42, steps);
    Require(again.size() == a.size() && again.begin()->second.x == a.begin()->second.x,
            "the same seed gave other episodes");
    const auto other_seed = conformance::PlayRecorded(*one, *policy, 43, one->Spec().max_steps);
    Require(other_seed.empty() || other_seed.begin()->second.x != a.begin()->second.x, "another seed gave the same episode");
  });

  checks.Run("records_agree_with_what_agents_saw", [&] {
    auto env = make(2, 1);
    const auto& s = env->Spec();
    std::vector<EpisodeRecord> records;
    env->SetRecorder([&](EpisodeRecord&& r) {
      if (r.id == 0) records.push_back(std::move(r));
    });
    env->Reset(9);
    auto policy = registry.Create<Policy>("random");
    std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning);
    // Game 0's observations, actions and rewards as the caller saw them, per step of its episode.
    std::vector<float> seen_obs, seen_reward;
    std::vector<int32_t> seen_action;
    while (records.empty()) {
      Require(seen_reward.size() < static_cast<std::size_t>(s.max_steps + 1) * s.num_learning,
              "episode 0 was not recorded within max_steps");
      policy->Act(*env, false, actions);
      const bool first_episode = env->EpisodeId(0) == 0;
      if (first_episode) {
        seen_obs.insert(seen_obs.end(), env->Observations().begin(), env->Observations().begin() + s.num_learning * s.obs_size);
        seen_action.insert(seen_action.end(), actions.begin(), actions.begin() + s.num_learning);
      }
      env->Step(actions);
      if (first_episode) seen_reward.insert(seen_reward.end(), env->Rewards().begin(), env->Rewards().begin() + s.num_learning);
    }
    env->SetRecorder({});
    const EpisodeRecord& r = records.front();
    r.Validate("environment '" + name + "'");
    Require(r.environment == name, "the record names environment '" + r.environment + "'");
    Require(r.num_learning == s.num_learning && r.num_agents == s.num_agents, "the record's agent counts differ from Spec()");
    Require(r.observation == seen_obs, "the recorded observations differ from those the agents acted on");
    Require(r.reward == seen_reward, "the recorded rewards differ from Rewards()");
    for (std::size_t k = 0; k < seen_action.size(); ++k) {
      const int t = static_cast<int>(k / s.num_learning), p = static_cast<int>(k % s.num_learning);
      const int expected = r.alive[r.StateIndex(t, p)] ? seen_action[k] : -1;
      Require(r.action[k] == expected, "step row " + std::to_string(t) + ", learning agent " + std::to_string(p) +
                                           ": recorded action " + std::to_string(r.action[k]) + ", expected " +
                                           std::to_string(expected));
    }
  });

  checks.Run("reset_from_state_reproduces_the_game", [&] {
    auto a = make(1, 1);
    auto b = make(1, 1);
    a->Reset(5);
    std::vector<int32_t> actions(a->Spec().num_learning, 0);
    for (int t = 0; t < 3; ++t) a->Step(actions);
    b->ResetFromState(0, a->State(0), 0, 0);
    const auto& s = a->Spec();
    for (int t = 0; t < 5 && !a->EpisodeDone()[0]; ++t) {
      Require(std::equal(a->Observations().begin(), a->Observations().end(), b->Observations().begin(), b->Observations().end()),
              "observations differ " + std::to_string(t) + " steps after ResetFromState");
      for (int i = 0; i < s.num_learning; ++i) actions[i] = (t + i) % s.num_actions;
      a->Step(actions);
      b->Step(actions);
      Require(std::equal(a->Rewards().begin(), a->Rewards().end(), b->Rewards().begin(), b->Rewards().end()),
              "rewards differ on step " + std::to_string(t + 1) + " after ResetFromState");
    }
  });

  checks.Run("refuses_bad_actions", [&] {
    auto env = make(2, 1);
    const auto& s = env->Spec();
    env->Reset(1);
    std::vector<int32_t> too_few(static_cast<std::size_t>(s.num_learning), 0);
    conformance::RequireThrows<ConfigError>([&] { env->Step(too_few); }, "an action buffer for one game of two");
    std::vector<int32_t> actions(static_cast<std::size_t>(s.num_envs) * s.num_learning, 0);
    Require(env->Alive()[0] == 1, "agent 0 of game 0 is not alive after a reset");
    actions[0] = s.num_actions;
    conformance::RequireThrows<ConfigError>([&] { env->Step(actions); }, "action " + std::to_string(s.num_actions));
  });
  return checks.Take();
}

}  // namespace prefmarl
