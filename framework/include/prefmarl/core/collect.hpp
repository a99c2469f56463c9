// Playing a fixed set of episodes with a policy: the loop behind `prefmarl rollout`, `evaluate`
// and the evaluations of training and fine-tuning runs.
//
// Episodes 0..episodes-1 are played from `seed` (episode k is reset from DeriveSeed(seed, k) and
// samples its actions from a stream of its own; see environment.hpp), so the set of episodes
// depends only on the seed and the policy, never on the batch size or the thread count. Finished
// records reach the sink in episode order.
#pragma once

#include <cstdint>
#include <functional>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/policy.hpp"

namespace prefmarl {

struct CollectProgress {
  int64_t done = 0;       // episodes finished, in order
  int64_t total = 0;
  int64_t successes = 0;
  int64_t env_steps = 0;  // steps of the finished episodes
  double seconds = 0.0;
};

struct CollectOptions {
  int64_t episodes = 0;
  uint64_t seed = 0;
  // Most likely actions instead of samples.
  bool greedy = false;
  // Store the learning agents' observations in the records (the reward models need them; evaluators
  // do not).
  bool with_observations = true;
  // Called about once a second and at the end.
  std::function<void(const CollectProgress&)> progress;
};

struct CollectSummary {
  int64_t episodes = 0;
  int64_t successes = 0;
  int64_t env_steps = 0;
  double mean_return = 0.0;
  double seconds = 0.0;
  double SuccessRate() const { return episodes ? static_cast<double>(successes) / episodes : 0.0; }
  // Normal-approximation 95 % interval of the success rate, clipped to [0, 1].
  double SuccessCiHalfWidth() const;
};

// Plays the episodes; `sink` (may be empty: nothing is recorded) gets every record in id order.
// Leaves env reset and without a recorder.
CollectSummary CollectEpisodes(Environment& env, Policy& policy, const CollectOptions& options,
                               const std::function<void(EpisodeRecord&&)>& sink);

}  // namespace prefmarl
