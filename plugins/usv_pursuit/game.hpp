// The USV game's parameters and a read-only view of one game, shared by the environment, the
// evader behaviours and the scripted pursuer policy of this plugin.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "prefmarl/core/params.hpp"

namespace prefmarl::usv {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kKnot = 1852.0 / 3600.0;  // m/s

// Wraps an angle to [-pi, pi).
double WrapAngle(double angle);

// The game's parameters (docs/usv_pursuit.md), read once from the resolved Params.
struct GameConfig {
  double area_half_width = 0, island_radius = 0, dt = 0;
  int max_steps = 0, num_pursuers = 0, num_evaders = 0;
  double pursuer_speed = 0, evader_speed = 0;  // m/s
  int pursuer_life = 0, evader_life = 0;
  double detection_range = 0, attack_range = 0;
  double pursuer_spawn_radius = 0, evader_spawn_radius_min = 0, evader_spawn_radius_max = 0;
  std::vector<double> heading_actions;
  double max_turn_rate = 0;
  bool evaders_attack = false;
  double reward_win = 0, reward_lose = 0, reward_collision = 0, reward_intercept = 0;
  std::string evader_policy;

  // Throws ConfigError for combinations the per-key ranges cannot express.
  static GameConfig FromParams(const Params& params);
  int NumAgents() const { return num_pursuers + num_evaders; }
  int ObsSize() const { return 9 + 5 * (num_pursuers - 1) + 5 * num_evaders; }
  // Heading change the low-level controller makes toward relative heading `relative`.
  double Turn(double relative) const;
};

// One game's state as [agent] arrays (pursuers first), valid until the game is stepped.
struct GameView {
  const GameConfig* config = nullptr;
  const double *x = nullptr, *y = nullptr, *theta = nullptr, *cos_theta = nullptr, *sin_theta = nullptr;
  const int32_t* life = nullptr;
  const uint8_t* alive = nullptr;
  int step = 0;  // steps played in this episode
};

}  // namespace prefmarl::usv
