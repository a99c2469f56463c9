// What the USV pursuit game declares its records hold besides positions and the alive flag
// (EnvironmentSpec::state_fields, pair_flags), as usv_pursuit declares it and episode files name
// it, and the layout of its rows of Environment::StateRows(). Library prefmarl::usv_domain.
#pragma once

#include <string>
#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode.hpp"

namespace prefmarl::usv {

// Positions in StateFields(), which is what AgentStates::fields and EpisodeRecord::field_values
// hold in the game's own records.
enum StateFieldIndex : int {
  kTheta = 0,  // heading, rad in [-pi, pi)
  kSpeed = 1,  // m/s
  kLife = 2,   // hits left (count)
  kNumFields = 3,
};
// theta, v (real) and life (count), in the order of StateFieldIndex.
std::vector<StateFieldSpec> StateFields();

// The one pair flag: pursuer and evader within attack range after the move, before combat.
inline constexpr const char* kInRangeFlag = "combat";
inline constexpr int kInRange = 0;  // its position in PairFlags()
std::vector<std::string> PairFlags();

// The columns of the game's rows of Environment::StateRows() (x, y, StateFields(), alive).
enum StateColumn : int { kStateX = 0, kStateY, kStateTheta, kStateSpeed, kStateLife, kStateAlive, kNumStateFields };

// ConfigError naming `who`, the fields it reads and the ones declared, unless `declared` is the
// game's (StateFields()): what a component that reads the game's states at these positions checks.
void RequireGameStateFields(const std::vector<StateFieldSpec>& declared, const std::string& who);

// The index of the in-range flag in `episode`'s pair flags; FileError naming `who` and the flags
// the episode declares when it has none.
int InRangeFlag(const EpisodeRecord& episode, const std::string& who);

}  // namespace prefmarl::usv
