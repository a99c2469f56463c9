#include "prefmarl/episode.hpp"

#include <algorithm>
#include <cmath>

#include "prefmarl/error.hpp"

namespace prefmarl {

void AgentStates::Resize(int num_agents) {
  x.assign(num_agents, 0.0);
  y.assign(num_agents, 0.0);
  theta.assign(num_agents, 0.0);
  v.assign(num_agents, 0.0);
  life.assign(num_agents, 0);
  alive.assign(num_agents, 0);
}

int EpisodeRecord::EventKind(std::string_view name) const {
  const auto found = std::find(event_kinds.begin(), event_kinds.end(), name);
  return found == event_kinds.end() ? -1 : static_cast<int>(found - event_kinds.begin());
}

const char* ToString(Outcome outcome) {
  switch (outcome) {
    case Outcome::kWin: return "win";
    case Outcome::kLoss: return "loss";
    case Outcome::kTimeout: return "timeout";
  }
  return "?";
}

Outcome OutcomeFromString(const std::string& text) {
  for (auto o : {Outcome::kWin, Outcome::kLoss, Outcome::kTimeout}) {
    if (text == ToString(o)) return o;
  }
  throw FileError("unknown outcome '" + text + "'; expected win, loss or timeout");
}

void EpisodeRecord::Allocate(int new_length, bool with_observations) {
  length = new_length;
  const std::size_t states = static_cast<std::size_t>(length + 1) * num_agents;
  const std::size_t steps = static_cast<std::size_t>(length) * num_learning;
  x.resize(states);
  y.resize(states);
  theta.resize(states);
  v.resize(states);
  life.resize(states);
  alive.resize(states);
  observation.resize(with_observations ? steps * obs_size : 0);
  action.resize(steps);
  reward.resize(steps);
  combat.resize(steps * NumOthers());
}

void EpisodeRecord::Validate(const std::string& where) const {
  auto fail = [&](const std::string& what) {
    throw FileError(where + ": episode " + std::to_string(id) + ": " + what);
  };
  if (num_learning <= 0 || num_agents < num_learning) fail("bad agent counts");
  if (length < 0) fail("negative length");
  const std::size_t states = static_cast<std::size_t>(length + 1) * num_agents;
  const std::size_t steps = static_cast<std::size_t>(length) * num_learning;
  auto check = [&](std::size_t size, std::size_t expected, const char* name) {
    if (size != expected) {
      fail(std::string("array '") + name + "' has " + std::to_string(size) + " values, expected " +
           std::to_string(expected));
    }
  };
  check(x.size(), states, "x");
  check(y.size(), states, "y");
  check(theta.size(), states, "theta");
  check(v.size(), states, "v");
  check(life.size(), states, "life");
  check(alive.size(), states, "alive");
  if (!observation.empty()) check(observation.size(), steps * obs_size, "observation");
  check(action.size(), steps, "action");
  check(reward.size(), steps, "reward");
  check(combat.size(), steps * NumOthers(), "combat");
  for (const auto* column : {&x, &y, &theta, &v}) {
    for (std::size_t i = 0; i < column->size(); ++i) {
      if (std::isfinite((*column)[i])) continue;
      const char* name = column == &x ? "x" : column == &y ? "y" : column == &theta ? "theta" : "v";
      fail("state " + std::to_string(i / num_agents) + " (after step " + std::to_string(i / num_agents) + "), agent " +
           std::to_string(i % num_agents) + ": " + name + " is " + std::to_string((*column)[i]) +
           "; positions, headings and speeds must be finite");
    }
  }
  for (std::size_t i = 0; i < action.size(); ++i) {
    if (action[i] >= -1 && (num_actions <= 0 || action[i] < num_actions)) continue;
    fail("step " + std::to_string(i / num_learning + 1) + ", agent " + std::to_string(i % num_learning) +
         ": action " + std::to_string(action[i]) + " is outside the action set (" +
         (num_actions > 0 ? "0.." + std::to_string(num_actions - 1) + ", " : std::string()) + "-1 for not alive)");
  }
  for (const auto& e : events) {
    if (e.kind < 0 || static_cast<std::size_t>(e.kind) >= event_kinds.size()) {
      fail("event at step " + std::to_string(e.step) + " is of kind " + std::to_string(e.kind) + "; the environment declares " +
           std::to_string(event_kinds.size()) + " event kinds");
      continue;
    }
    const std::string at = KindName(e) + " event at step " + std::to_string(e.step);
    if (e.step < 0 || e.step > length) fail(at + " is outside the episode (" + std::to_string(length) + " steps)");
    if (e.agent < 0 || e.agent >= num_agents) {
      fail(at + " names agent " + std::to_string(e.agent) + "; agents are 0.." + std::to_string(num_agents - 1));
    }
    for (const auto* list : {&e.others, &e.damaged_by}) {
      for (const int32_t agent : *list) {
        if (agent < 0 || agent >= num_agents) {
          fail(at + " lists agent " + std::to_string(agent) + "; agents are 0.." + std::to_string(num_agents - 1));
        }
      }
    }
  }
}

EpisodeRecord LastSteps(const EpisodeRecord& episode, int steps) {
  if (steps < 0) throw ConfigError("LastSteps: " + std::to_string(steps) + " steps; expected 0 or more");
  if (steps >= episode.length) return episode;
  const int first = episode.length - steps;  // the window's first state; its steps are first+1..length
  EpisodeRecord window = episode;
  window.seed = 0;
  window.Allocate(steps, !episode.observation.empty());
  const auto copy_rows = [](const auto& from, auto& to, std::size_t row_size, std::size_t first_row) {
    if (to.empty()) return;  // no observations, or no evaders to be in range of
    std::copy(from.begin() + static_cast<std::ptrdiff_t>(first_row * row_size),
              from.begin() + static_cast<std::ptrdiff_t>(first_row * row_size + to.size()), to.begin());
  };
  const std::size_t agents = static_cast<std::size_t>(episode.num_agents);
  const std::size_t pursuers = static_cast<std::size_t>(episode.num_learning);
  const auto row = static_cast<std::size_t>(first);
  copy_rows(episode.x, window.x, agents, row);
  copy_rows(episode.y, window.y, agents, row);
  copy_rows(episode.theta, window.theta, agents, row);
  copy_rows(episode.v, window.v, agents, row);
  copy_rows(episode.life, window.life, agents, row);
  copy_rows(episode.alive, window.alive, agents, row);
  copy_rows(episode.observation, window.observation, pursuers * episode.obs_size, row);
  copy_rows(episode.action, window.action, pursuers, row);
  copy_rows(episode.reward, window.reward, pursuers, row);
  copy_rows(episode.combat, window.combat, pursuers * episode.NumOthers(), row);
  window.events.clear();
  for (const Event& event : episode.events) {
    if (event.step <= first) continue;
    window.events.push_back(event);
    window.events.back().step -= first;
  }
  return window;
}

}  // namespace prefmarl
