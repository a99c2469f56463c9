// Registration of the USV game's components.
#include <memory>

#include "heuristic.hpp"
#include "prefmarl/core/plugin.hpp"
#include "usv_pursuit.hpp"

PREFMARL_PLUGIN("usv_pursuit") {
  using namespace prefmarl;
  registrar.Add<Environment>(
      "usv_pursuit", "USV swarm pursuit-evasion: pursuers defend an island against rushing evaders",
      usv::UsvPursuit::Specs(), [](const Params& p) { return std::make_unique<usv::UsvPursuit>(p); });
  registrar.Add<Policy>(
      "heuristic", "Scripted usv_pursuit pursuers: exact assignment, lead intercept, island/boundary avoidance",
      usv::HeuristicPolicy::Specs(), [](const Params& p) { return std::make_unique<usv::HeuristicPolicy>(p); });
}
