// Environment: a batch of N independent games stepped together.
//
// Use this interface for any multi-agent game whose learning agents pick discrete actions. The
// batch is a structure of arrays: every output below is one flat array over [env][agent] (and
// [obs] for observations), written in place by each step, with no allocation per step.
//
// Episodes and seeds: Reset(seed) numbers episodes 0, 1, 2, ... in the order games start them
// (game e starts episode e, then each finished game starts the next free number, in game order).
// Episode k is reset from DeriveSeed(seed, k), and the actions a policy samples in it come from
// ActionRng(e), re-seeded from that episode seed, so an episode's trajectory depends only on the
// seed, its number and the policy, never on the batch size or the thread count.
//
// Auto-reset: a game whose episode ends in Step() starts its next episode at once; its
// observations and alive mask are then those of the new episode, and FinalObservations() keeps
// the last observation of the finished one (for bootstrapping a value on timeout).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/core/scene.hpp"

namespace prefmarl {

struct EnvironmentSpec {
  int num_envs = 0;        // N games in the batch
  int num_learning = 0;    // learning agents per game
  int num_agents = 0;      // all agents per game (learning + scripted agents)
  int obs_size = 0;        // floats per learning agent's observation
  int num_actions = 0;     // discrete actions 0..num_actions-1
  int max_steps = 0;       // an episode has at most this many steps
  // The kinds of event its records hold (Event::kind indexes this list), in the order the episode
  // files number them, at most 127.
  std::vector<std::string> event_kinds;
  // What an agent's state holds besides its position and whether it is alive (a heading, a
  // speed, hit points): AgentStates::fields, EpisodeRecord::field_values and the columns of
  // StateRows() between y and alive, in this order.
  std::vector<StateFieldSpec> state_fields;
  // Per-step flags of each (learning agent, other agent) pair (e.g. "in range of each other"):
  // EpisodeRecord::flag_values, in this order.
  std::vector<std::string> pair_flags;
  // Every name of the three lists is snake_case (lower-case letters, digits, '_') and distinct
  // within its list; no state field is named x, y or alive, no pair flag observation, action or
  // reward (the arrays every record has).
};

// ConfigError naming `where` and the name when the declaration breaks the rules above.
void ValidateDeclaration(const EnvironmentSpec& spec, const std::string& where);

// A row of Environment::StateRows(): x, y, the declared state fields in order, alive.
inline constexpr int kStateRowX = 0;
inline constexpr int kStateRowY = 1;
inline constexpr int kStateRowFirstField = 2;
inline int StateRowWidth(const EnvironmentSpec& spec) { return static_cast<int>(spec.state_fields.size()) + 3; }
inline int StateRowAlive(const EnvironmentSpec& spec) { return static_cast<int>(spec.state_fields.size()) + 2; }

// How many games an environment steps together and on how many threads: set by whoever creates
// it (a command, a stage) through CreateEnvironment(), never by naming a plugin's parameters.
// Every environment declares the parameters of EnvironmentBatch::Specs() beside its own and sizes
// its batch with FromParams(); the conformance suite checks both.
struct EnvironmentBatch {
  int num_envs = 1;     // games stepped together, >= 1
  int num_threads = 1;  // threads stepping them, >= 0 (0: ResolveThreadCount); results never depend on it

  // False with a message naming the field, its value and the constraint.
  bool IsValid(std::string* error) const;
  // The two declared parameters (name, default, doc) an environment appends to its own.
  static ParamSpecs Specs();
  // The batch of an environment's resolved parameters.
  static EnvironmentBatch FromParams(const Params& params);
  // The batch a mapping of environment parameters (a config file, --set) asks for, `defaults`
  // for what it does not name; ConfigError naming `where`, the key and the value when a value is
  // not a whole number >= 1.
  static EnvironmentBatch FromYaml(const YAML::Node& params, const EnvironmentBatch& defaults, const std::string& where);
};

class Environment;

// Creates environment `name` through `registry` from `params` (a mapping, may be null), with
// `batch` in place of any batch the params name. ConfigError for an invalid batch; the registry's
// errors for an unknown name or parameter.
std::shared_ptr<Environment> CreateEnvironment(const Registry& registry, const std::string& name, const YAML::Node& params,
                                               const EnvironmentBatch& batch);

// The environment a command plays when it is given none: the only one registered. ConfigError
// when none or several are registered, listing them and asking for `flag` ("--env").
std::string DefaultEnvironment(const Registry& registry, const std::string& flag);

// The static scene (Environment::StaticScene()) of the environment that played an episode: the
// component `environment` created through `registry` from the recorded parameters `params_yaml`
// (EpisodeRecord / EpisodeFileHeader) as a batch of one game.
Scene RecordedScene(const Registry& registry, const std::string& environment, const std::string& params_yaml);
// Likewise its Environment::Style().
EpisodeStyle RecordedStyle(const Registry& registry, const std::string& environment, const std::string& params_yaml);

// Summary of an episode that just ended (available for envs with EpisodeDone() set).
struct EpisodeSummary {
  int64_t id = -1;
  uint64_t seed = 0;
  int length = 0;
  Outcome outcome = Outcome::kTimeout;
  double mean_return = 0.0;  // mean over learning agents of the sum of their rewards
};

class Environment : public Component {
 public:
  static constexpr const char* kInterfaceName = "environment";
  ~Environment() override;

  const EnvironmentSpec& Spec() const { return spec_; }

  // Starts a new set of episodes: game e starts episode first_episode + e.
  void Reset(uint64_t seed, int64_t first_episode = 0);
  // Restarts game `env` from a given state (replaying a record). The episode keeps number
  // `episode_id`; its seed is recorded as 0 and its ActionRng is seeded from `action_seed`.
  void ResetFromState(int env, const AgentStates& state, int64_t episode_id, uint64_t action_seed);

  // Advances every game by one step. `actions` has num_envs*num_learning entries in [0, A) for
  // alive agents; entries of agents that are not alive are ignored. Throws ConfigError on a size
  // mismatch or an out-of-range action of an alive agent.
  void Step(std::span<const int32_t> actions);

  // [env][agent][obs]: what each learning agent observes now (all zeros if not alive).
  std::span<const float> Observations() const { return observations_; }
  // [env][agent]: reward of the last step.
  std::span<const float> Rewards() const { return rewards_; }
  // [env][agent]: 1 if the agent acts on the next step (after an auto-reset: in the new episode).
  std::span<const uint8_t> Alive() const { return alive_; }
  // [env][agent]: 1 if the last step was this agent's final transition (it was alive at the
  // start of the step and died, or its episode ended).
  std::span<const uint8_t> AgentDone() const { return agent_done_; }
  // [env]: 1 if the game's episode ended on the last step; Truncated(): ended by the time limit.
  std::span<const uint8_t> EpisodeDone() const { return episode_done_; }
  std::span<const uint8_t> Truncated() const { return truncated_; }
  // [env][agent][obs]: observation after the final step of an episode that just ended.
  std::span<const float> FinalObservations() const { return final_observations_; }
  const EpisodeSummary& LastEpisode(int env) const { return last_episode_[env]; }

  // [env][agent][StateRowWidth(Spec())]: the full state of every agent of every game now (after
  // an auto-reset: the new episode's state 0), as floats x, y, the declared state fields, alive
  // (0/1); what an online reward model reads. Kept up to date by Reset() and Step(), written in
  // place (no allocation).
  std::span<const float> StateRows() const { return states_; }
  // Same layout: the state after the final step of the games whose episode ended on the last
  // step (EpisodeDone()), before the auto-reset replaced it; other games' rows are stale.
  std::span<const float> FinalStateRows() const { return final_states_; }

  // Identity of the episode game `env` is playing now.
  int64_t EpisodeId(int env) const { return episode_id_[env]; }
  uint64_t EpisodeSeed(int env) const { return episode_seed_[env]; }
  int EpisodeStep(int env) const { return episode_step_[env]; }
  // Random stream for the actions of game `env` (re-seeded at each episode start).
  Rng& ActionRng(int env) { return action_rng_[env]; }

  // Current full state of game `env` (every agent's position, declared fields and alive flag),
  // for scripted policies, renderers and tests.
  virtual AgentStates State(int env) const = 0;

  // What pictures of this environment's episodes draw beneath the tracks (its playing area,
  // obstacles), from its parameters; validated (ValidateScene). Empty: the picture is fitted to
  // the tracks.
  Scene StaticScene() const;
  // What pictures call its agents and how they mark its events; validated (ValidateStyle).
  EpisodeStyle Style() const;

  // Recording: when a sink is set, every game records its episodes (with observations when
  // `with_observations`) and passes each finished record to the sink, in the order episodes end
  // (game order within a step). Unset it with an empty function.
  using EpisodeSink = std::function<void(EpisodeRecord&&)>;
  void SetRecorder(EpisodeSink sink, bool with_observations = true);
  bool Recording() const { return static_cast<bool>(sink_); }

 protected:
  // Subclasses call this from their constructor once the sizes are known.
  void InitBatch(const EnvironmentSpec& spec);

  // Reset game `env` from `seed` (episode start); fill its observations and alive mask.
  virtual void DoResetEnv(int env, uint64_t seed) = 0;
  virtual void DoResetFromState(int env, const AgentStates& state) = 0;
  // Step every game in [begin, end) (called from several threads on disjoint ranges): write
  // rewards, agent_done, episode_done, truncated, observations and alive for those games. Games
  // whose episode ended are reset by the base class afterwards. When recording, append the
  // step to the game's record via MutableRecord(env).
  virtual void DoStep(std::span<const int32_t> actions, int begin, int end) = 0;
  // Writes the outcome of the episode game `env` just finished.
  virtual Outcome DoOutcome(int env) const = 0;
  // Starts the record of game `env` (state 0, parameters) when recording.
  virtual void DoBeginRecord(int env, EpisodeRecord& record) const = 0;
  // Writes game `env`'s current state as num_agents rows of StateRowWidth(Spec()) floats (see
  // StateRows()). The default goes through State(env), which allocates; a game whose Step() must
  // not allocate overrides it.
  virtual void DoWriteState(int env, float* rows) const;

  // Sets the number of threads Step() uses (the batch is split by game ranges); 0 = the process's
  // share of its cores (ResolveThreadCount, parallel.hpp).
  void SetNumThreads(int num_threads);

  // The shapes of StaticScene(); the default draws none.
  virtual Scene DoStaticScene() const;
  // Style(); the default is the framework's words and grey crosses.
  virtual EpisodeStyle DoStyle() const;

  std::span<float> MutableObservations() { return observations_; }
  std::span<float> MutableRewards() { return rewards_; }
  std::span<uint8_t> MutableAlive() { return alive_; }
  std::span<uint8_t> MutableAgentDone() { return agent_done_; }
  std::span<uint8_t> MutableEpisodeDone() { return episode_done_; }
  std::span<uint8_t> MutableTruncated() { return truncated_; }
  EpisodeRecord& MutableRecord(int env) { return records_[env]; }
  bool RecordingObservations() const { return record_observations_; }

 private:
  void StartEpisode(int env, int64_t id, uint64_t seed);

  EnvironmentSpec spec_;
  void WriteState(int env);

  std::vector<float> observations_, rewards_, final_observations_, states_, final_states_;
  std::vector<uint8_t> alive_, agent_done_, episode_done_, truncated_;
  std::vector<EpisodeSummary> last_episode_;
  std::vector<double> returns_;
  std::vector<int64_t> episode_id_;
  std::vector<uint64_t> episode_seed_;
  std::vector<int> episode_step_;
  std::vector<Rng> action_rng_;
  std::vector<EpisodeRecord> records_;
  EpisodeSink sink_;
  bool record_observations_ = true;
  uint64_t seed_ = 0;
  int64_t next_episode_ = 0;
  std::shared_ptr<class ThreadPool> pool_;
};

}  // namespace prefmarl
