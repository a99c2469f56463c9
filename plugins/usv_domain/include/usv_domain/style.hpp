// How pictures of the USV pursuit game name its agents and mark its events (usv_pursuit's
// Environment::DoStyle()): pursuers and evaders, kills as crosses, wrecks as ringed crosses,
// arrivals at the island as red triangles. Library prefmarl::usv_domain.
#pragma once

#include "prefmarl/core/scene.hpp"

namespace prefmarl::usv {

EpisodeStyle Style();

}  // namespace prefmarl::usv
