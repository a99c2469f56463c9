// Hand-built records of the USV pursuit game for tests of its criteria and teachers: the
// framework's EpisodeBuilder (prefmarl/testing/episode_builder.hpp) on the game's declaration
// (schema.hpp, events.hpp), in the game's words. Agents 0..P-1 are the pursuers, P..P+E-1 the
// evaders; every agent starts with 3 hits of life.
//
//   const EpisodeRecord episode = usv::EpisodeBuilder(2, 1, 10).Track(0, {{0, 0}, {10, 0}}).Crash(1, 4).Record();
#pragma once

#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "prefmarl/testing/episode_builder.hpp"
#include "usv_domain/events.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::usv {

class EpisodeBuilder {
 public:
  // Pursuer i stands at (-400 + 200 i, -500) (inside the default circle, away from the paths the
  // tests draw near the origin); evader e at (-400 + 200 e, 1500).
  EpisodeBuilder(int pursuers, int evaders, int length) : builder_(pursuers, evaders, length, Declaration()) {
    builder_.Fill("life", 3);
  }

  EpisodeBuilder& Place(int agent, int t, double x, double y) {
    builder_.Place(agent, t, x, y);
    return *this;
  }
  // Puts `agent` at track[k] in state k, and at the track's last point after it ends; m.
  EpisodeBuilder& Track(int agent, const std::vector<std::pair<double, double>>& track) {
    builder_.Track(agent, track);
    return *this;
  }
  // Not alive, and no life left, from state t on (it died on step t).
  EpisodeBuilder& Kill(int agent, int t) {
    builder_.Kill(agent, t).Set("life", agent, t, 0);
    return *this;
  }
  // Pursuer p and evader e (0-based among evaders) in range on step t (1..length).
  EpisodeBuilder& Engage(int t, int p, int e) {
    builder_.Flag(kInRangeFlag, t, p, e);
    return *this;
  }
  // Pursuer p hits the island (or, with kind "boundary_exit", leaves the square) on step t.
  EpisodeBuilder& Crash(int p, int t, std::string_view kind = "island_collision") {
    builder_.Event(kind, p, t);
    return Kill(p, t);
  }
  // `agent` is killed on step t by `attackers` (global indices): the kill event and Kill().
  EpisodeBuilder& KilledBy(int agent, int t, const std::vector<int32_t>& attackers) {
    builder_.Event(agent < builder_.Record().num_learning ? "pursuer_killed" : "evader_killed", agent, t, attackers, attackers);
    return Kill(agent, t);
  }
  EpisodeBuilder& Id(int64_t id) {
    builder_.Id(id);
    return *this;
  }
  const EpisodeRecord& Record() const { return builder_.Record(); }

 private:
  static EnvironmentSpec Declaration() {
    EnvironmentSpec declaration;
    declaration.event_kinds = EventKinds();
    declaration.state_fields = StateFields();
    declaration.pair_flags = PairFlags();
    return declaration;
  }
  testing::EpisodeBuilder builder_;
};

}  // namespace prefmarl::usv
