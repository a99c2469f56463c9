#include "prefmarl/core/episode.hpp"

#include <algorithm>
#include <cmath>

#include "prefmarl/core/error.hpp"

namespace prefmarl {

void AgentStates::Resize(int num_agents, int num_fields) {
  x.assign(num_agents, 0.0);
  y.assign(num_agents, 0.0);
  fields.assign(static_cast<std::size_t>(num_fields), std::vector<double>(static_cast<std::size_t>(num_agents), 0.0));
  alive.assign(num_agents, 0);
}

int EpisodeRecord::EventKind(std::string_view name) const {
  const auto found = std::find(event_kinds.begin(), event_kinds.end(), name);
  return found == event_kinds.end() ? -1 : static_cast<int>(found - event_kinds.begin());
}

int EpisodeRecord::FieldIndex(std::string_view name) const {
  const auto found = std::find_if(state_fields.begin(), state_fields.end(), [&](const StateFieldSpec& f) { return f.name == name; });
  return found == state_fields.end() ? -1 : static_cast<int>(found - state_fields.begin());
}

int EpisodeRecord::PairFlagIndex(std::string_view name) const {
  const auto found = std::find(pair_flags.begin(), pair_flags.end(), name);
  return found == pair_flags.end() ? -1 : static_cast<int>(found - pair_flags.begin());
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
  alive.resize(states);
  field_values.resize(state_fields.size());
  for (auto& values : field_values) values.resize(states);
  observation.resize(with_observations ? steps * obs_size : 0);
  action.resize(steps);
  reward.resize(steps);
  flag_values.resize(pair_flags.size());
  for (auto& values : flag_values) values.resize(steps * NumOthers());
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
  check(alive.size(), states, "alive");
  if (field_values.size() != state_fields.size()) {
    fail(std::to_string(field_values.size()) + " arrays of state-field values for " + std::to_string(state_fields.size()) +
         " declared state fields");
  }
  for (std::size_t f = 0; f < state_fields.size(); ++f) check(field_values[f].size(), states, state_fields[f].name.c_str());
  if (!observation.empty()) check(observation.size(), steps * obs_size, "observation");
  check(action.size(), steps, "action");
  check(reward.size(), steps, "reward");
  if (flag_values.size() != pair_flags.size()) {
    fail(std::to_string(flag_values.size()) + " arrays of pair-flag values for " + std::to_string(pair_flags.size()) +
         " declared pair flags");
  }
  for (std::size_t k = 0; k < pair_flags.size(); ++k) check(flag_values[k].size(), steps * NumOthers(), pair_flags[k].c_str());
  const auto check_values = [&](const std::vector<float>& column, const std::string& name, FieldType type) {
    for (std::size_t i = 0; i < column.size(); ++i) {
      const float value = column[i];
      if (std::isfinite(value) && (type == FieldType::kReal || (value == std::nearbyint(value) && std::abs(value) < 2.1e9f))) {
        continue;
      }
      fail("state " + std::to_string(i / num_agents) + " (after step " + std::to_string(i / num_agents) + "), agent " +
           std::to_string(i % num_agents) + ": " + name + " is " + std::to_string(value) +
           (type == FieldType::kReal ? "; positions and real state fields must be finite"
                                     : "; a count field holds whole numbers (int32)"));
    }
  };
  check_values(x, "x", FieldType::kReal);
  check_values(y, "y", FieldType::kReal);
  for (std::size_t f = 0; f < state_fields.size(); ++f) check_values(field_values[f], state_fields[f].name, state_fields[f].type);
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

namespace {

// States first..first+steps of `episode` as states 0..steps of an episode of its own, the steps
// between them as its steps and their events with their steps shifted.
EpisodeRecord Window(const EpisodeRecord& episode, int first, int steps) {
  EpisodeRecord window = episode;
  window.Allocate(steps, !episode.observation.empty());
  const auto copy_rows = [](const auto& from, auto& to, std::size_t row_size, std::size_t first_row) {
    if (to.empty()) return;  // no observations, or no other agents to pair with
    std::copy(from.begin() + static_cast<std::ptrdiff_t>(first_row * row_size),
              from.begin() + static_cast<std::ptrdiff_t>(first_row * row_size + to.size()), to.begin());
  };
  const std::size_t agents = static_cast<std::size_t>(episode.num_agents);
  const std::size_t learning = static_cast<std::size_t>(episode.num_learning);
  const auto row = static_cast<std::size_t>(first);
  copy_rows(episode.x, window.x, agents, row);
  copy_rows(episode.y, window.y, agents, row);
  copy_rows(episode.alive, window.alive, agents, row);
  for (std::size_t f = 0; f < episode.field_values.size(); ++f) copy_rows(episode.field_values[f], window.field_values[f], agents, row);
  copy_rows(episode.observation, window.observation, learning * episode.obs_size, row);
  copy_rows(episode.action, window.action, learning, row);
  copy_rows(episode.reward, window.reward, learning, row);
  for (std::size_t k = 0; k < episode.flag_values.size(); ++k) {
    copy_rows(episode.flag_values[k], window.flag_values[k], learning * episode.NumOthers(), row);
  }
  window.events.clear();
  for (const Event& event : episode.events) {
    if (event.step <= first || event.step > first + steps) continue;
    window.events.push_back(event);
    window.events.back().step -= first;
  }
  return window;
}

}  // namespace

EpisodeRecord LastSteps(const EpisodeRecord& episode, int steps) {
  if (steps < 0) throw ConfigError("LastSteps: " + std::to_string(steps) + " steps; expected 0 or more");
  if (steps >= episode.length) return episode;
  EpisodeRecord window = Window(episode, episode.length - steps, steps);
  window.seed = 0;
  return window;
}

EpisodeRecord FirstSteps(const EpisodeRecord& episode, int steps) {
  if (steps < 0) throw ConfigError("FirstSteps: " + std::to_string(steps) + " steps; expected 0 or more");
  if (steps >= episode.length) return episode;
  EpisodeRecord prefix = Window(episode, 0, steps);
  prefix.outcome = Outcome::kTimeout;  // not decided yet
  return prefix;
}

}  // namespace prefmarl
