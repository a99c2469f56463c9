// Evader behaviours: how the scripted evaders choose their desired heading. Chosen by name with
// the environment's `evader_policy` parameter; add a behaviour by adding a row to the table in
// evaders.cpp.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "game.hpp"

namespace prefmarl::usv {

// Writes desired[j] for every evader j (0..E-1) that is alive in `game`; the controller then
// turns toward it at most max_turn_rate * dt per step.
using EvaderBehaviour = void (*)(const GameView& game, double* desired);

struct EvaderBehaviourInfo {
  const char* name;
  const char* summary;
  EvaderBehaviour behaviour;
};

std::span<const EvaderBehaviourInfo> EvaderBehaviours();
std::vector<std::string> EvaderBehaviourNames();
// Throws ConfigError naming the valid behaviours when `name` is unknown.
EvaderBehaviour FindEvaderBehaviour(const std::string& name);

}  // namespace prefmarl::usv
