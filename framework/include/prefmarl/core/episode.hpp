// The episode record: everything evaluators and reward models may know about one episode.
// Layout as in docs/formats.md ("Episode datasets"); docs/plugins.md reads one and builds one in a
// test (episode_builder.hpp). Agents 0..P-1 are the learning agents, P..P+E-1 the other agents
// (scripted). State t is the state after step t (state 0 is the reset state), so per-state arrays
// have length+1 rows and per-step arrays `length` rows; step arrays at row t belong to step t+1.
// Arrays are row-major flat vectors; the accessors below spell out the indexing.
//
// Every game is played on a plane, so positions and whether an agent is alive are the record's
// own; everything else an agent's state holds (a heading, a speed, hit points), what pairs of a
// learning agent and another agent are on each step (in range of each other) and what events
// happen are the environment's declaration (EnvironmentSpec): named fields, pair flags and event
// kinds, stored in episode files by name and read back by name. The USV game's are in
// plugins/usv_domain (schema.hpp, events.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace prefmarl {

// How a declared state field is stored: every value is a float in memory; a count field is
// stored (and fingerprinted) as int32, so it must hold whole numbers.
enum class FieldType : int8_t { kReal = 0, kCount = 1 };

// One per-agent, per-state quantity an environment declares (EnvironmentSpec::state_fields).
struct StateFieldSpec {
  std::string name;  // snake_case, not "x", "y" or "alive"
  FieldType type = FieldType::kReal;
  bool operator==(const StateFieldSpec&) const = default;
};

// State of every agent at one instant.
struct AgentStates {
  std::vector<double> x, y;  // positions
  // fields[f][agent]: declared state field f (EnvironmentSpec::state_fields order).
  std::vector<std::vector<double>> fields;
  std::vector<uint8_t> alive;
  void Resize(int num_agents, int num_fields);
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
  std::vector<float> x, y;
  std::vector<uint8_t> alive;
  // field_values[f]: per state [length+1][num_agents], the values of state_fields[f].
  std::vector<std::vector<float>> field_values;
  // Per step [length][P][obs_size], [length][P], [length][P].
  std::vector<float> observation;  // observation each learning agent acted on (state t), may be empty
  std::vector<int8_t> action;      // -1 for a learning agent that was not alive
  std::vector<float> reward;
  // flag_values[k]: per step [length][P][E], pair flag pair_flags[k] of (learning agent, other agent).
  std::vector<std::vector<uint8_t>> flag_values;
  std::vector<Event> events;

  std::string environment;  // component name that produced it
  std::string params_yaml;  // the environment's resolved parameters
  // The environment's declaration (EnvironmentSpec): its state fields, pair flags and event kinds.
  std::vector<StateFieldSpec> state_fields;
  std::vector<std::string> pair_flags;
  std::vector<std::string> event_kinds;  // Event::kind indexes it

  int NumOthers() const { return num_agents - num_learning; }
  std::size_t StateIndex(int t, int agent) const {
    return static_cast<std::size_t>(t) * num_agents + agent;
  }
  std::size_t StepIndex(int t, int agent) const {
    return static_cast<std::size_t>(t) * num_learning + agent;
  }
  // Where state field `name` / pair flag `name` sits in state_fields / pair_flags, -1 when the
  // environment declares none of that name: look it up once per episode, then index.
  int FieldIndex(std::string_view name) const;
  int PairFlagIndex(std::string_view name) const;
  float Field(int field, int t, int agent) const { return field_values[static_cast<std::size_t>(field)][StateIndex(t, agent)]; }
  // Pair flag `flag` of (learning agent p, other agent e in 0..E-1) on step t+1.
  bool PairFlag(int flag, int t, int p, int e) const {
    return flag_values[static_cast<std::size_t>(flag)][(static_cast<std::size_t>(t) * num_learning + p) * NumOthers() + e] != 0;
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

  // Sizes every array for `length` steps, one per declared field and flag (keeps events).
  void Allocate(int new_length, bool with_observations);
  // Throws FileError(`where` + what is inconsistent, naming the episode and the step or state) if
  // array sizes disagree with the counts and the declaration, a position or real field is not
  // finite, a count field is not a whole number, an action is outside [-1, num_actions), or an
  // event is of an undeclared kind or names an agent that does not exist.
  void Validate(const std::string& where) const;
};

// The last `steps` steps of `episode` as an episode of its own, what a person who watched only
// the end saw: states length-steps..length become states 0..steps, the step arrays of those steps
// become steps 1..steps, and events of those steps are kept with their steps shifted; events of
// earlier steps are dropped (an agent dead before the window is then simply not alive in any of
// its states). Keeps the id, counts, outcome, environment and parameters; seed 0, as for an
// episode that starts from a state. The whole episode when steps >= length; steps >= 0.
EpisodeRecord LastSteps(const EpisodeRecord& episode, int steps);
// The first `steps` steps of `episode`, as it stood then: states 0..steps, the step arrays and
// events of steps 1..steps; outcome timeout (undecided). What a running reward scores
// (RewardModel::RunningRewards). The whole episode when steps >= length; steps >= 0.
EpisodeRecord FirstSteps(const EpisodeRecord& episode, int steps);

}  // namespace prefmarl
