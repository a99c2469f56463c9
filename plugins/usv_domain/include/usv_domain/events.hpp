// The event kinds of the USV pursuit game, as usv_pursuit declares them (EnvironmentSpec::
// event_kinds) and episode files name them. Library prefmarl::usv_domain (plugins/usv_domain).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "prefmarl/core/episode.hpp"

namespace prefmarl::usv {

// Positions in EventKinds(), which is what Event::kind holds in the game's own records.
enum EventKindIndex : int32_t {
  kEvaderKilled = 0,     // agent = evader, others = pursuers that damaged it on the killing step
  kPursuerKilled = 1,    // agent = pursuer, others = evaders that damaged it on the killing step
  kIslandCollision = 2,  // agent = pursuer that hit the island
  kBoundaryExit = 3,     // agent = pursuer that left the operating square
  kArrival = 4,          // agent = evader that reached the island
};

// "evader_killed", "pursuer_killed", "island_collision", "boundary_exit", "arrival", in the order
// of EventKindIndex (the numbering of every episode file the game wrote).
std::vector<std::string> EventKinds();

// Where the kinds an evaluator reads sit in one episode's EpisodeRecord::event_kinds (-1: not
// declared), looked up once per episode.
struct EpisodeEventKinds {
  int evader_killed = -1, pursuer_killed = -1, island_collision = -1, boundary_exit = -1, arrival = -1;
  bool IsCrash(int kind) const { return kind >= 0 && (kind == island_collision || kind == boundary_exit); }
};
EpisodeEventKinds ResolveEventKinds(const EpisodeRecord& episode);

}  // namespace prefmarl::usv
