#include "usv_domain/events.hpp"

namespace prefmarl::usv {

std::vector<std::string> EventKinds() {
  return {"evader_killed", "pursuer_killed", "island_collision", "boundary_exit", "arrival"};
}

EpisodeEventKinds ResolveEventKinds(const EpisodeRecord& episode) {
  return {.evader_killed = episode.EventKind("evader_killed"),
          .pursuer_killed = episode.EventKind("pursuer_killed"),
          .island_collision = episode.EventKind("island_collision"),
          .boundary_exit = episode.EventKind("boundary_exit"),
          .arrival = episode.EventKind("arrival")};
}

}  // namespace prefmarl::usv
