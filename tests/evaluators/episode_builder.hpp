// Hand-built episode records for evaluator tests: every agent alive and standing still at a spot
// of its own unless a test moves, kills or engages it.
#pragma once

#include <utility>
#include <vector>

#include "prefmarl/episode.hpp"

namespace prefmarl::testing {

class EpisodeBuilder {
 public:
  // Pursuer i stands at (-400 + 200 i, -500) (inside the default circle, away from the paths the
  // tests draw near the origin); evader e at (-400 + 200 e, 1500).
  EpisodeBuilder(int pursuers, int evaders, int length) {
    record_.num_learning = pursuers;
    record_.num_agents = pursuers + evaders;
    record_.environment = "hand_built";
    record_.Allocate(length, /*with_observations=*/false);
    for (int a = 0; a < record_.num_agents; ++a) {
      const bool pursuer = a < pursuers;
      const int k = pursuer ? a : a - pursuers;
      for (int t = 0; t <= length; ++t) {
        const std::size_t i = record_.StateIndex(t, a);
        record_.x[i] = static_cast<float>(-400.0 + 200.0 * k);
        record_.y[i] = pursuer ? -500.0f : 1500.0f;
        record_.alive[i] = 1;
        record_.life[i] = 3;
      }
    }
  }

  // Puts `agent` at (x, y) in state t and every later state.
  EpisodeBuilder& Place(int agent, int t, double x, double y) {
    for (int s = t; s <= record_.length; ++s) {
      record_.x[record_.StateIndex(s, agent)] = static_cast<float>(x);
      record_.y[record_.StateIndex(s, agent)] = static_cast<float>(y);
    }
    return *this;
  }
  // Not alive from state t on (it died on step t).
  EpisodeBuilder& Kill(int agent, int t) {
    for (int s = t; s <= record_.length; ++s) {
      record_.alive[record_.StateIndex(s, agent)] = 0;
      record_.life[record_.StateIndex(s, agent)] = 0;
    }
    return *this;
  }
  // Pursuer p and evader e (0-based among evaders) in range on step t (1..length).
  EpisodeBuilder& Engage(int t, int p, int e) {
    record_.combat[(static_cast<std::size_t>(t - 1) * record_.num_learning + p) * record_.NumOthers() + e] = 1;
    return *this;
  }
  // Pursuer p hits the island (or leaves the square) on step t.
  EpisodeBuilder& Crash(int p, int t, EventType type = EventType::kIslandCollision) {
    record_.events.push_back({type, t, p, {}, {}});
    return Kill(p, t);
  }
  const EpisodeRecord& Record() const { return record_; }

 private:
  EpisodeRecord record_;
};

}  // namespace prefmarl::testing
