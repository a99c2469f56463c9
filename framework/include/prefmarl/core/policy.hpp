// Policy: chooses the actions of every learning agent of an environment batch.
//
// Scripted policies (a plugin's `heuristic`, the built-in `random`) and trained ones (made by an
// Algorithm, or loaded from a checkpoint) are used the same way: by `prefmarl rollout`,
// `prefmarl evaluate` and the experiment apps.
#pragma once

#include <span>

#include "prefmarl/core/component.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/hdf5.hpp"

namespace prefmarl {

class Policy : public Component {
 public:
  static constexpr const char* kInterfaceName = "policy";
  ~Policy() override;

  // Writes actions[e * num_learning + i] for every game e and learning agent i of `env`, in
  // [0, num_actions) for alive agents and -1 for the others. `greedy` asks for the most likely
  // action instead of a sample; sampling draws from env.ActionRng(e). Throws ConfigError if the
  // policy cannot drive this environment (e.g. observation size differs).
  void Act(Environment& env, bool greedy, std::span<int32_t> actions);

  // Trained policies keep their weights in a checkpoint group (checkpoint.hpp). Scripted ones
  // keep nothing: the defaults say so (SaveState writes nothing; LoadState refuses).
  virtual void SaveState(h5::Group& group) const;
  virtual void LoadState(const h5::Group& group);

 protected:
  virtual void DoAct(Environment& env, bool greedy, std::span<int32_t> actions) = 0;
};

}  // namespace prefmarl
