// Helpers shared by the USV game's tests: making the environment through the registry (as every
// user does) and hand-placing states.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {

inline std::shared_ptr<Environment> MakeUsv(const std::string& yaml_params = "{}") {
  return LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load(yaml_params));
}

// Every agent alive with the spec's default speeds and `life`, all at (x, y) = far apart on a
// ring of radius 1000 m, heading 0.
inline AgentStates RingState(int pursuers, int evaders, int life = 3) {
  AgentStates s;
  s.Resize(pursuers + evaders, usv::kNumFields);
  for (int i = 0; i < pursuers + evaders; ++i) {
    const double angle = 6.283185307179586 * i / (pursuers + evaders);
    s.x[i] = 1000.0 * std::cos(angle);
    s.y[i] = 1000.0 * std::sin(angle);
    s.fields[usv::kSpeed][i] = i < pursuers ? 25.0 * 1852.0 / 3600.0 : 35.0 * 1852.0 / 3600.0;
    s.fields[usv::kLife][i] = life;
    s.alive[i] = 1;
  }
  return s;
}

}  // namespace prefmarl::testing
