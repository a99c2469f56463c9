// Small reward-model problems shared by the reward tests: random episodes of a small game, the
// inputs of its environment, labels a linear model of action shares can learn, and data encoded
// in memory.
#pragma once

#include <string>
#include <vector>

#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/reward/reward_training.hpp"

namespace prefmarl {

// Plays random episodes on a small game (short episodes keep the checks fast).
inline std::vector<EpisodeRecord> RandomEpisodes(int count, uint64_t seed, int max_steps = 300) {
  auto env = LoadedRegistry().Create<Environment>(
      "usv_pursuit", YAML::Load("{num_envs: 4, max_steps: " + std::to_string(max_steps) + "}"));
  std::vector<EpisodeRecord> records;
  env->SetRecorder([&](EpisodeRecord&& r) { records.push_back(std::move(r)); });
  env->Reset(seed);
  auto policy = LoadedRegistry().Create<Policy>("random");
  std::vector<int32_t> actions(4 * 5);
  while (static_cast<int>(records.size()) < count) {
    policy->Act(*env, false, actions);
    env->Step(actions);
  }
  records.resize(count);
  return records;
}

inline RewardModelInputs UsvInputs(int max_steps = 300) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{max_steps: " + std::to_string(max_steps) + "}"));
  return {"usv_pursuit", env->Spec().num_learning, env->Spec().num_agents, env->Spec().obs_size, env->Spec().num_actions};
}

// A planted preference a linear model of action shares can express: the data are random
// episodes, labelled good when the pursuer turned left more than right.
inline std::vector<LabelRecord> LeftTurnLabels(const std::vector<EpisodeRecord>& records) {
  std::vector<LabelRecord> labels;
  for (const auto& r : records) {
    LabelRecord label;
    label.episode = r.id;
    label.criterion = "left_turns";
    label.source = "test";
    label.agents.resize(r.num_learning);
    for (int i = 0; i < r.num_learning; ++i) {
      int left = 0, right = 0;
      for (int t = 0; t < r.length; ++t) {
        left += r.action[r.StepIndex(t, i)] == 2;
        right += r.action[r.StepIndex(t, i)] == 0;
      }
      label.agents[i].verdict = left > right ? Verdict::kGood : Verdict::kPoor;
    }
    labels.push_back(label);
  }
  return labels;
}

// The linear model's training on these small problems: every epoch run, large steps, one thread.
inline RewardTrainingOptions SmallProblemOptions(int epochs, uint64_t seed = 1) {
  RewardTrainingOptions options;
  options.seed = seed;
  options.max_epochs = epochs;
  options.patience = epochs;
  options.batch_episodes = 8;
  options.learning_rate = 0.05;
  options.threads = 1;
  return options;
}

inline RewardData InMemoryData(RewardModel& model, const std::vector<EpisodeRecord>& records, std::vector<LabelRecord> labels) {
  RewardData data;
  data.episodes_path = "<memory>";
  data.criterion = labels.front().criterion;
  data.inputs = model.Inputs();
  for (std::size_t k = 0; k < records.size(); ++k) {
    data.index.emplace(records[k].id, k);
    data.episodes.push_back(model.Encode(records[k]));
  }
  data.labels = std::move(labels);
  return data;
}

}  // namespace prefmarl
