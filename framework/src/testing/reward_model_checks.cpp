// The RewardModel suite (conformance.hpp).
#include <algorithm>
#include <cmath>
#include <map>

#include "check_list.hpp"
#include "prefmarl/nn/tape.hpp"
#include "prefmarl/reward/reward_model.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

namespace {

// What one online pass saw: per (episode, agent) the rewards given, and the finished records.
struct OnlinePass {
  std::map<std::pair<int64_t, int>, std::vector<float>> rewards;
  std::map<int64_t, EpisodeRecord> records;
  int misplaced = 0;  // nonzero rewards where no trajectory ended
};

// Plays random actions for `steps` steps; with a model, runs it online beside the batch.
OnlinePass Play(Environment& env, Policy& policy, RewardModel* model, uint64_t seed, int steps) {
  OnlinePass pass;
  env.SetRecorder([&](EpisodeRecord&& r) { pass.records.emplace(r.id, std::move(r)); });
  env.Reset(seed);
  if (model) model->Begin(env);
  const int P = env.Spec().num_learning;
  std::vector<int32_t> actions(static_cast<std::size_t>(env.Spec().num_envs) * P);
  for (int t = 0; t < steps; ++t) {
    policy.Act(env, false, actions);
    env.Step(actions);
    if (!model) continue;
    model->Observe(env, actions);
    const auto terminal = model->TerminalRewards();
    const auto done = env.AgentDone();
    for (std::size_t k = 0; k < terminal.size(); ++k) {
      const int e = static_cast<int>(k) / P;
      const int64_t id = env.EpisodeDone()[e] ? env.LastEpisode(e).id : env.EpisodeId(e);
      if (done[k]) {
        pass.rewards[{id, static_cast<int>(k) % P}].push_back(terminal[k]);
      } else if (terminal[k] != 0.0f) {
        ++pass.misplaced;
      }
    }
  }
  env.SetRecorder({});
  return pass;
}

std::vector<const EncodedEpisode*> Pointers(const std::vector<EncodedEpisode>& episodes) {
  std::vector<const EncodedEpisode*> out;
  for (const auto& e : episodes) out.push_back(&e);
  return out;
}

std::vector<float> Scores(RewardModel& model, std::span<const EncodedEpisode* const> batch, int num_learning) {
  nn::Tape tape(nn::Tape::Mode::kInference);
  const auto v = tape.Value(model.Score(tape, batch));
  Require(v.rows() == static_cast<int>(batch.size()) * num_learning && v.cols() == 1,
          "Score() of " + std::to_string(batch.size()) + " episodes gave " + std::to_string(v.rows()) + " x " +
              std::to_string(v.cols()) + ", expected " + std::to_string(batch.size() * num_learning) + " x 1");
  return std::vector<float>(v.data(), v.data() + v.size());
}

}  // namespace

std::vector<CheckResult> CheckRewardModel(const Registry& registry, const std::string& name,
                                          const std::string& environment, const YAML::Node& params,
                                          float online_tolerance) {
  return CheckRewardModel(registry, [&] { return registry.Create<RewardModel>(name, params); }, environment,
                          online_tolerance);
}

std::vector<CheckResult> CheckRewardModel(const Registry& registry,
                                          const std::function<std::shared_ptr<RewardModel>()>& make,
                                          const std::string& environment, float online_tolerance) {
  conformance::CheckList checks;
  const auto env = CreateEnvironment(registry, environment, YAML::Node(), {6, 1});
  const auto policy = registry.Create<Policy>("random");
  const EnvironmentSpec& spec = env->Spec();
  const RewardModelInputs inputs{env->ComponentName(), spec.num_learning, spec.num_agents, spec.obs_size, spec.num_actions};
  const int P = spec.num_learning;
  std::shared_ptr<RewardModel> model;
  std::vector<EncodedEpisode> encoded;
  checks.Run("configures_and_fits_input_statistics", [&] {
    model = make();
    model->Configure(inputs, 5);
    const FeedbackLevel level = model->DefaultLevel();
    Require(level == FeedbackLevel::kAgent || level == FeedbackLevel::kTeam, "no feedback level");
    // Input statistics from a first set of episodes, as training would fit them.
    for (const auto& [id, record] : Play(*env, *policy, nullptr, 11, 250).records) encoded.push_back(model->Encode(record));
    Require(encoded.size() >= 4, "250 steps of 6 games ended only " + std::to_string(encoded.size()) + " episodes");
    model->FitInputStatistics(Pointers(encoded));
  });
  if (encoded.size() < 4) return checks.Take();

  checks.Run("finite_scores_independent_of_the_batch", [&] {
    const auto forward = Pointers(encoded);
    const std::vector<const EncodedEpisode*> backward(forward.rbegin(), forward.rend());
    const std::vector<float> a = Scores(*model, forward, P), b = Scores(*model, backward, P);
    const std::size_t n = forward.size();
    for (std::size_t k = 0; k < n; ++k) {
      for (int i = 0; i < P; ++i) {
        const float x = a[k * P + i], y = b[(n - 1 - k) * P + i];
        const std::string agent = "episode " + std::to_string(forward[k]->id) + " agent " + std::to_string(i);
        Require(std::isfinite(x), agent + ": a score that is not finite");
        Require(std::abs(x - y) <= 1e-5f, agent + ": the score depends on the other episodes of its batch");
      }
    }
    // A model that ignored its input would score every agent alike.
    Require(*std::max_element(a.begin(), a.end()) - *std::min_element(a.begin(), a.end()) > 1e-6f,
            "every agent of " + std::to_string(n) + " episodes gets the same score");
  });

  checks.Run("online_rewards_equal_offline_scores", [&] {
    const OnlinePass pass = Play(*env, *policy, model.get(), 23, 300);
    Require(pass.misplaced == 0, std::to_string(pass.misplaced) + " rewards given where no trajectory ended");
    Require(pass.records.size() >= 4, "300 steps ended only " + std::to_string(pass.records.size()) + " episodes");
    std::vector<EncodedEpisode> episodes;
    for (const auto& [id, record] : pass.records) episodes.push_back(model->Encode(record));
    const std::vector<float> offline = Scores(*model, Pointers(episodes), P);
    int early_deaths = 0, differing = 0;
    float largest_difference = 0.0f;
    std::string first_difference;
    for (std::size_t k = 0; k < episodes.size(); ++k) {
      for (int i = 0; i < P; ++i) {
        const std::string agent = "episode " + std::to_string(episodes[k].id) + " agent " + std::to_string(i);
        const auto it = pass.rewards.find({episodes[k].id, i});
        Require(it != pass.rewards.end(), agent + " got no online reward");
        Require(it->second.size() == 1, agent + " got " + std::to_string(it->second.size()) + " online rewards");
        const float difference = std::abs(it->second[0] - offline[k * P + i]);
        largest_difference = std::max(largest_difference, difference);
        if (difference > online_tolerance && differing++ == 0) {
          first_difference = agent + ", step " + std::to_string(episodes[k].last_step[i]) +
                             " (its trajectory's last, where the online reward is given): online reward " +
                             std::to_string(it->second[0]) + ", offline score " + std::to_string(offline[k * P + i]);
        }
        early_deaths += episodes[k].last_step[i] >= 0 && episodes[k].last_step[i] < episodes[k].length - 1;
      }
    }
    Require(differing == 0,
            "online rewards differ from offline scores for " + std::to_string(differing) + " of " +
                std::to_string(episodes.size() * P) + " agents by more than " + std::to_string(online_tolerance) +
                " (at most " + std::to_string(largest_difference) + "); first at " + first_difference +
                ". A likely cause: the online path read env.Observations() after the step, the current step's "
                "observation, where an agent's step t pairs its action with the observation it acted on, the "
                "previous step's (EpisodeRecord::Observation(t, p)); keep each observation for the next Observe() "
                "(docs/plugins.md, \"A reward-model plugin\")");
    Require(early_deaths > 0, "no agent died before its episode ended in the online pass (play longer)");
  });

  checks.Run("running_rewards_equal_offline_scores_of_the_steps_so_far", [&] {
    // A model that gives running rewards (RewardModel::GivesRunningRewards) scores, on every step,
    // each agent's trajectory so far: what Score() gives the episode cut after that step
    // (FirstSteps). One that does not refuses to be asked.
    if (!model->GivesRunningRewards()) {
      env->Reset(29);
      conformance::RequireThrows<ConfigError>([&] { model->Begin(*env, true); }, "running rewards it does not give");
      return;
    }
    struct Running {
      int64_t id;
      int steps, agent;
      float reward;
    };
    std::vector<Running> given;
    std::map<int64_t, EpisodeRecord> records;
    env->SetRecorder([&](EpisodeRecord&& r) { records.emplace(r.id, std::move(r)); });
    env->Reset(29);
    model->Begin(*env, true);
    const int games = env->Spec().num_envs;
    std::vector<int> steps_so_far(static_cast<std::size_t>(games), 0);
    std::vector<uint8_t> acting(env->Alive().begin(), env->Alive().end());
    std::vector<int32_t> actions(static_cast<std::size_t>(games) * P);
    int misplaced = 0;
    for (int t = 0; t < 200; ++t) {
      policy->Act(*env, false, actions);
      env->Step(actions);
      model->Observe(*env, actions);
      const auto running = model->RunningRewards();
      const auto done = env->AgentDone();
      for (int e = 0; e < games; ++e) {
        const int steps = ++steps_so_far[static_cast<std::size_t>(e)];
        for (int i = 0; i < P; ++i) {
          const std::size_t k = static_cast<std::size_t>(e) * P + i;
          if (acting[k] && !done[k]) {
            // Every third step, so that the offline check stays small.
            if (steps % 3 == 0) given.push_back({env->EpisodeId(e), steps, i, running[k]});
          } else if (running[k] != 0.0f) {
            ++misplaced;
          }
        }
        if (env->EpisodeDone()[e]) steps_so_far[static_cast<std::size_t>(e)] = 0;
      }
      acting.assign(env->Alive().begin(), env->Alive().end());
    }
    env->SetRecorder({});
    Require(misplaced == 0, std::to_string(misplaced) + " running rewards given to agents that did not act or whose "
                                                        "trajectory ended (those get 0)");
    std::vector<EncodedEpisode> prefixes;
    std::vector<const Running*> checked;
    for (const Running& r : given) {
      const auto it = records.find(r.id);
      if (it == records.end()) continue;  // an episode still running when the pass stopped
      prefixes.push_back(model->Encode(FirstSteps(it->second, r.steps)));
      checked.push_back(&r);
    }
    Require(checked.size() >= 20, "only " + std::to_string(checked.size()) + " running rewards of finished episodes");
    const std::vector<float> offline = Scores(*model, Pointers(prefixes), P);
    float lowest = checked.front()->reward, highest = lowest;
    for (std::size_t k = 0; k < checked.size(); ++k) {
      const Running& r = *checked[k];
      const float expected = offline[k * P + r.agent];
      Require(std::abs(r.reward - expected) <= online_tolerance,
              "episode " + std::to_string(r.id) + " agent " + std::to_string(r.agent) + " after " +
                  std::to_string(r.steps) + " steps: running reward " + std::to_string(r.reward) +
                  ", offline score of its first " + std::to_string(r.steps) + " steps " + std::to_string(expected));
      lowest = std::min(lowest, r.reward);
      highest = std::max(highest, r.reward);
    }
    Require(highest - lowest > 1e-6f, "every running reward is the same");
  });

  checks.Run("augmentation_is_seeded_and_scores", [&] {
    // Augment() may declare no symmetry; one that does transforms every episode, the same way
    // from the same seed (training is reproducible), into episodes the model can score.
    Rng first_rng(7), second_rng(7);
    std::vector<EncodedEpisode> first(encoded.size()), second(encoded.size());
    std::size_t augmented = 0;
    for (std::size_t k = 0; k < encoded.size(); ++k) {
      const std::string where = "episode " + std::to_string(encoded[k].id);
      const bool a = model->Augment(encoded[k], first[k], first_rng), b = model->Augment(encoded[k], second[k], second_rng);
      Require(a == b, where + ": Augment() declared a symmetry once and not the second time");
      if (!a) continue;
      ++augmented;
      Require(first[k].features == second[k].features, where + ": two augmentations from the same seed differ");
      Require(first[k].action == encoded[k].action && first[k].last_step == encoded[k].last_step,
              where + ": the augmented episode has other actions or trajectory ends");
    }
    Require(augmented == 0 || augmented == encoded.size(),
            "Augment() transformed " + std::to_string(augmented) + " of " + std::to_string(encoded.size()) + " episodes");
    if (augmented == 0) return;
    for (const float score : Scores(*model, Pointers(first), P)) {
      Require(std::isfinite(score), "an augmented episode has a score that is not finite");
    }
  });

  checks.Run("saved_model_scores_the_same", [&] {
    conformance::ScratchFile file("reward_model.h5");
    model->SetScale({0.25, 2.0});
    model->Save(file.Path(), {{"criterion", "conformance"}});
    const auto loaded = RewardModel::Load(file.Path(), registry);
    Require(loaded->ComponentName() == model->ComponentName(), "the loaded model is '" + loaded->ComponentName() + "'");
    Require(loaded->Inputs() == model->Inputs(), "the loaded model has other inputs");
    Require(loaded->Scale().std == 2.0 && loaded->Scale().mean == 0.25, "the loaded model has another scale");
    Require(RewardModel::ReadAttribute(file.Path(), "criterion") == "conformance", "the attribute did not round-trip");
    const auto batch = Pointers(encoded);
    Require(Scores(*loaded, batch, P) == Scores(*model, batch, P), "the loaded model scores otherwise");
  });

  checks.Run("refuses_what_was_not_made_for_it", [&] {
    RewardModelInputs other = model->Inputs();
    other.num_learning += 1;
    other.num_agents += 1;
    auto mismatched = make();
    mismatched->Configure(other, 5);
    conformance::RequireThrows<ConfigError>([&] { mismatched->Begin(*env); }, "a batch of another shape");
    const OnlinePass pass = Play(*env, *policy, nullptr, 3, 120);
    Require(!pass.records.empty(), "120 steps ended no episode");
    const EpisodeRecord& episode = pass.records.begin()->second;
    conformance::RequireThrows<FileError>([&] { mismatched->Encode(episode); }, "an episode of another shape");
    nn::Tape tape;
    conformance::RequireThrows<ConfigError>([&] { model->Score(tape, {}); }, "an empty batch");
    auto unconfigured = make();
    conformance::RequireThrows<ConfigError>([&] { unconfigured->Encode(episode); }, "Encode() before Configure()");
    conformance::RequireThrows<ConfigError>([&] { model->Observe(*env, std::vector<int32_t>(3)); },
                                            "Observe() with 3 actions");
  });
  return checks.Take();
}

}  // namespace prefmarl
