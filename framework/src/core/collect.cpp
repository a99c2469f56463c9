#include "prefmarl/core/collect.hpp"

#include <chrono>
#include <cmath>
#include <map>

#include "prefmarl/core/error.hpp"

namespace prefmarl {

double CollectSummary::SuccessCiHalfWidth() const {
  if (episodes < 2) return std::nan("");
  const double p = SuccessRate();
  return 1.96 * std::sqrt(p * (1.0 - p) / static_cast<double>(episodes));
}

CollectSummary CollectEpisodes(Environment& env, Policy& policy, const CollectOptions& options,
                               const std::function<void(EpisodeRecord&&)>& sink) {
  if (options.episodes < 1) throw ConfigError("episodes must be >= 1, got " + std::to_string(options.episodes));
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  CollectSummary summary;
  CollectProgress progress;
  progress.total = options.episodes;
  // Episodes end in an order that depends on the batch; records wait here until their turn.
  std::map<int64_t, EpisodeRecord> pending;
  if (sink) {
    env.SetRecorder(
        [&](EpisodeRecord&& record) {
          if (record.id >= options.episodes) return;
          const int64_t id = record.id;
          pending.emplace(id, std::move(record));
        },
        options.with_observations);
  }
  env.Reset(options.seed);
  const auto& spec = env.Spec();
  std::vector<int32_t> actions(static_cast<std::size_t>(spec.num_envs) * spec.num_learning);
  // Outcomes of finished episodes by id, so that counting is in id order too.
  std::map<int64_t, EpisodeSummary> finished;
  auto last_report = start;
  while (summary.episodes < options.episodes) {
    policy.Act(env, options.greedy, actions);
    env.Step(actions);
    for (int e = 0; e < spec.num_envs; ++e) {
      if (env.EpisodeDone()[e] && env.LastEpisode(e).id < options.episodes) {
        finished.emplace(env.LastEpisode(e).id, env.LastEpisode(e));
      }
    }
    for (auto it = finished.find(summary.episodes); it != finished.end(); it = finished.find(summary.episodes)) {
      const EpisodeSummary& s = it->second;
      summary.successes += IsSuccess(s.outcome);
      summary.env_steps += s.length;
      summary.mean_return += s.mean_return;
      if (sink) {
        auto record = pending.find(s.id);
        sink(std::move(record->second));
        pending.erase(record);
      }
      finished.erase(it);
      ++summary.episodes;
    }
    const auto now = Clock::now();
    if (options.progress && (now - last_report > std::chrono::seconds(1) || summary.episodes == options.episodes)) {
      progress.done = summary.episodes;
      progress.successes = summary.successes;
      progress.env_steps = summary.env_steps;
      progress.seconds = std::chrono::duration<double>(now - start).count();
      options.progress(progress);
      last_report = now;
    }
  }
  env.SetRecorder({});
  summary.mean_return /= static_cast<double>(summary.episodes);
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace prefmarl
