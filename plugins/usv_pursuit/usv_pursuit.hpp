// The USV pursuit-evasion game of docs/usv_pursuit.md as a batch of N games.
//
// Pursuers (agents 0..P-1) learn; evaders (P..P+E-1) follow a named scripted behaviour
// (evaders.hpp). Every number of the spec is a parameter (UsvPursuit::ParamSpecs()). The state of
// all games lives in flat [game][agent] arrays; Step() touches no heap memory unless recording.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "evaders.hpp"
#include "game.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl::usv {

class UsvPursuit final : public Environment {
 public:
  explicit UsvPursuit(const Params& params);

  static ParamSpecs Specs();

  AgentStates State(int env) const override;
  const GameConfig& Config() const { return config_; }
  // Read-only view of game `env` (for the scripted policies of this plugin).
  GameView View(int env) const;

 protected:
  void DoResetEnv(int env, uint64_t seed) override;
  void DoResetFromState(int env, const AgentStates& state) override;
  void DoStep(std::span<const int32_t> actions, int begin, int end) override;
  Outcome DoOutcome(int env) const override { return outcome_[env]; }
  void DoBeginRecord(int env, EpisodeRecord& record) const override;
  void DoWriteState(int env, float* rows) const override;
  // The operating square (boundary) and the island (obstacle).
  Scene DoStaticScene() const override;
  EpisodeStyle DoStyle() const override;

 private:
  void StepGame(int env, const int32_t* actions);
  void WriteObservations(int env, float* out);
  void AppendRecordState(int env, EpisodeRecord& record, int t) const;
  // Clears the per-episode bookkeeping of game `env` and writes its observations and alive mask.
  void BeginEpisode(int env);
  std::size_t AgentIndex(int env, int agent) const {
    return static_cast<std::size_t>(env) * num_agents_ + agent;
  }

  GameConfig config_;
  int num_agents_;
  int obs_size_;
  EvaderBehaviour evader_behaviour_;
  // Turn applied by each action after the controller's rate limit, its cosine and sine.
  std::vector<double> action_turn_, action_cos_, action_sin_;

  // [game][agent].
  std::vector<double> x_, y_, theta_, cos_, sin_, v_;
  std::vector<int32_t> life_;
  std::vector<uint8_t> alive_;
  // [game][agent] scratch of one step: alive at its start, wrecked on it, sort buffers.
  std::vector<uint8_t> alive_start_, collided_;
  std::vector<double> sort_key_;
  std::vector<int> sort_index_;
  // [game][evader]: desired heading scratch.
  std::vector<double> desired_;
  // [game][pursuer][evader]: in attack range this step; [game][evader][pursuer]: ever damaged.
  std::vector<uint8_t> in_range_, damaged_;
  std::vector<Outcome> outcome_;
};

}  // namespace prefmarl::usv
