// Hand-built episode records for evaluator tests and the evaluator conformance suite
// (conformance.hpp): every agent alive and standing still at a spot of its own unless a test
// moves, kills or engages it. Agents 0..P-1 are the pursuers, P..P+E-1 the evaders; state t is
// the state after step t (state 0 = the reset state), as in episode.hpp.
//
//   const EpisodeRecord episode = EpisodeBuilder(2, 1, 10).Track(0, {{0, 0}, {10, 0}}).Crash(1, 4).Record();
#pragma once

#include <string_view>
#include <utility>
#include <vector>

#include "prefmarl/episode.hpp"

namespace prefmarl {

class EpisodeBuilder {
 public:
  // Pursuer i stands at (-400 + 200 i, -500) (inside the default circle, away from the paths the
  // tests draw near the origin); evader e at (-400 + 200 e, 1500).
  EpisodeBuilder(int pursuers, int evaders, int length) {
    record_.num_learning = pursuers;
    record_.num_agents = pursuers + evaders;
    record_.environment = "hand_built";
    // The declaration of usv_pursuit (plugins/usv_domain, events.hpp and schema.hpp), in its
    // order, so that built records and recorded ones are read alike.
    record_.event_kinds = {"evader_killed", "pursuer_killed", "island_collision", "boundary_exit", "arrival"};
    record_.state_fields = {{"theta", FieldType::kReal}, {"v", FieldType::kReal}, {"life", FieldType::kCount}};
    record_.pair_flags = {"combat"};
    record_.Allocate(length, /*with_observations=*/false);
    for (int a = 0; a < record_.num_agents; ++a) {
      const bool pursuer = a < pursuers;
      const int k = pursuer ? a : a - pursuers;
      for (int t = 0; t <= length; ++t) {
        const std::size_t i = record_.StateIndex(t, a);
        record_.x[i] = static_cast<float>(-400.0 + 200.0 * k);
        record_.y[i] = pursuer ? -500.0f : 1500.0f;
        record_.alive[i] = 1;
        record_.field_values[kLife][i] = 3;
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
  // Puts `agent` at track[k] in state k, and at the track's last point after it ends; m.
  EpisodeBuilder& Track(int agent, const std::vector<std::pair<double, double>>& track) {
    for (std::size_t k = 0; k < track.size() && static_cast<int>(k) <= record_.length; ++k) {
      Place(agent, static_cast<int>(k), track[k].first, track[k].second);
    }
    return *this;
  }
  // Not alive from state t on (it died on step t).
  EpisodeBuilder& Kill(int agent, int t) {
    for (int s = t; s <= record_.length; ++s) {
      record_.alive[record_.StateIndex(s, agent)] = 0;
      record_.field_values[kLife][record_.StateIndex(s, agent)] = 0;
    }
    return *this;
  }
  // Pursuer p and evader e (0-based among evaders) in range on step t (1..length).
  EpisodeBuilder& Engage(int t, int p, int e) {
    record_.flag_values[kInRange][(static_cast<std::size_t>(t - 1) * record_.num_learning + p) * record_.NumOthers() + e] = 1;
    return *this;
  }
  // Pursuer p hits the island (or, with kind "boundary_exit", leaves the square) on step t.
  EpisodeBuilder& Crash(int p, int t, std::string_view kind = "island_collision") {
    record_.events.push_back({record_.EventKind(kind), t, p, {}, {}});
    return Kill(p, t);
  }
  // `agent` is killed on step t by `attackers` (global indices): the kill event and Kill().
  EpisodeBuilder& KilledBy(int agent, int t, const std::vector<int32_t>& attackers) {
    const int kind = record_.EventKind(agent < record_.num_learning ? "pursuer_killed" : "evader_killed");
    record_.events.push_back({kind, t, agent, attackers, attackers});
    return Kill(agent, t);
  }
  EpisodeBuilder& Id(int64_t id) {
    record_.id = id;
    return *this;
  }
  const EpisodeRecord& Record() const { return record_; }

 private:
  static constexpr std::size_t kLife = 2, kInRange = 0;  // positions in state_fields, pair_flags
  EpisodeRecord record_;
};

}  // namespace prefmarl
