// The episode record: everything evaluators and reward models may know about one episode.
// Layout as in docs/formats.md ("Episode datasets"); docs/plugins.md reads one and builds one in a
// test (episode_builder.hpp). Agents 0..P-1 are the learning agents, P..P+E-1 the other agents
// (scripted). State t is the state after step t (state 0 is the reset state), so per-state arrays
// have length+1 rows and per-step arrays `length` rows; step arrays at row t belong to step t+1.
// Arrays are row-major flat vectors; the accessors below spell out the indexing.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace prefmarl {

// State of every agent at one instant.
struct AgentStates {
  std::vector<double> x, y, theta, v;  // m, m, rad in [-pi, pi), m/s
  std::vector<int32_t> life;
  std::vector<uint8_t> alive;
  void Resize(int num_agents);
  int NumAgents() const { return static_cast<int>(x.size()); }
};

// Something that happened to one agent on one step. Its kind is one of the event kinds the
// environment declares (EnvironmentSpec::event_kinds, kept in every record as
// EpisodeRecord::event_kinds and in episode files by name); `kind` indexes that list.
struct Event {
  int32_t kind;   // index into EpisodeRecord::event_kinds
  int32_t step;   // the step (1..length) on which it happened
  int32_t agent;  // global agent index
  std::vector<int32_t> others;  // the agents involved on that step (e.g. the attackers of a kill)
  std::vector<int32_t> damaged_by;  // every agent that ever damaged it (kills only)
};

enum class Outcome : int8_t { kWin = 0, kLoss = 1, kTimeout = 2 };
const char* ToString(Outcome outcome);  // "win", "loss", "timeout"
Outcome OutcomeFromString(const std::string& text);
inline bool IsSuccess(Outcome o) { return o != Outcome::kLoss; }

struct EpisodeRecord {
  int64_t id = 0;       // index of the episode within its collection
  uint64_t seed = 0;    // reset seed (0 with from_state)
  int num_learning = 0;  // P
  int num_agents = 0;    // P + E
  int obs_size = 0;
  int num_actions = 0;   // size of the action set; 0 = not known (actions are then only checked >= -1)
  int length = 0;        // number of steps
  Outcome outcome = Outcome::kTimeout;

  // Per state [length+1][num_agents].
  std::vector<float> x, y, theta, v;
  std::vector<int32_t> life;
  std::vector<uint8_t> alive;
  // Per step [length][P][obs_size], [length][P], [length][P], [length][P][E].
  std::vector<float> observation;  // observation each learning agent acted on (state t), may be empty
  std::vector<int8_t> action;      // -1 for a learning agent that was not alive
  std::vector<float> reward;
  std::vector<uint8_t> combat;     // pursuer x evader in attack range, after move, before combat
  std::vector<Event> events;

  std::string environment;  // component name that produced it
  std::string params_yaml;  // the environment's resolved parameters
  // The event kinds its environment declares (EnvironmentSpec::event_kinds); Event::kind indexes it.
  std::vector<std::string> event_kinds;

  int NumOthers() const { return num_agents - num_learning; }
  std::size_t StateIndex(int t, int agent) const {
    return static_cast<std::size_t>(t) * num_agents + agent;
  }
  std::size_t StepIndex(int t, int pursuer) const {
    return static_cast<std::size_t>(t) * num_learning + pursuer;
  }
  // combat pair (pursuer p, evader index e in 0..E-1) of step t+1.
  bool InRange(int t, int p, int e) const {
    return combat[(static_cast<std::size_t>(t) * num_learning + p) * NumOthers() + e] != 0;
  }
  const float* Observation(int t, int p) const {
    return observation.data() + StepIndex(t, p) * obs_size;
  }
  bool Success() const { return IsSuccess(outcome); }
  // The index of event kind `name` in event_kinds, -1 when the environment declares no such kind:
  // look a kind up once per episode, then compare Event::kind.
  int EventKind(std::string_view name) const;
  // The name of `event`'s kind.
  const std::string& KindName(const Event& event) const { return event_kinds[static_cast<std::size_t>(event.kind)]; }

  // Sizes every array for `length` steps (keeps events).
  void Allocate(int new_length, bool with_observations);
  // Throws FileError(`where` + what is inconsistent, naming the episode and the step or state) if
  // array sizes disagree with the counts, a position, heading or speed is not finite, an action
  // is outside [-1, num_actions), or an event is of an undeclared kind or names an agent that does
  // not exist.
  void Validate(const std::string& where) const;
};

// The last `steps` steps of `episode` as an episode of its own, what a person who watched only
// the end saw: states length-steps..length become states 0..steps, the step arrays of those steps
// become steps 1..steps, and events of those steps are kept with their steps shifted; events of
// earlier steps are dropped (an agent dead before the window is then simply not alive in any of
// its states). Keeps the id, counts, outcome, environment and parameters; seed 0, as for an
// episode that starts from a state. The whole episode when steps >= length; steps >= 0.
EpisodeRecord LastSteps(const EpisodeRecord& episode, int steps);

}  // namespace prefmarl
