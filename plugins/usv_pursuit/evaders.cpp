#include "evaders.hpp"

#include <cmath>

#include "prefmarl/core/error.hpp"

namespace prefmarl::usv {
namespace {

// The paper's "naive rush": head straight for the island centre.
void Rush(const GameView& game, double* desired) {
  const int P = game.config->num_pursuers;
  for (int j = 0; j < game.config->num_evaders; ++j) {
    if (game.alive[P + j]) desired[j] = std::atan2(-game.y[P + j], -game.x[P + j]);
  }
}

constexpr EvaderBehaviourInfo kBehaviours[] = {
    {"rush", "head straight for the island centre (the paper's naive rush)", &Rush},
};

}  // namespace

std::span<const EvaderBehaviourInfo> EvaderBehaviours() { return kBehaviours; }

std::vector<std::string> EvaderBehaviourNames() {
  std::vector<std::string> names;
  for (const auto& info : kBehaviours) names.emplace_back(info.name);
  return names;
}

EvaderBehaviour FindEvaderBehaviour(const std::string& name) {
  for (const auto& info : kBehaviours) {
    if (name == info.name) return info.behaviour;
  }
  std::string valid;
  for (const auto& n : EvaderBehaviourNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("environment 'usv_pursuit': unknown evader_policy '" + name + "'; valid: " + valid);
}

}  // namespace prefmarl::usv
