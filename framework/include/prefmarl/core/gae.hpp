// Generalised advantage estimation over a rollout of T steps of K agent slots (games x learning
// agents), with per-agent masks: a slot's trajectory may end on any step (the agent died, the
// episode terminated, or it was truncated by the time limit), and the slot may start a new episode
// on the next step (auto-reset). Arrays are time-major: element (t, k) is at t * K + k.
//
// A slot's samples are the steps its agent acted on (valid). The reward of its final transition,
// including a learned terminal reward (algorithm.hpp, RewardHook), sits on its last valid step,
// the step whose `terminal` or `truncated` flag ends the trajectory; rewards on steps that are not
// valid are ignored.
#pragma once

#include <cstdint>
#include <span>

namespace prefmarl {

struct GaeInputs {
  int steps = 0;  // T
  int slots = 0;  // K
  std::span<const float> rewards;      // [T][K]
  std::span<const float> values;       // [T][K] critic value of the observation acted on
  std::span<const uint8_t> valid;      // [T][K] the slot's agent acted on step t (a sample)
  std::span<const uint8_t> terminal;   // [T][K] step t ended the agent's trajectory with no future
                                       //        (it died, or its episode was won or lost)
  std::span<const uint8_t> truncated;  // [T][K] step t ended the trajectory by the time limit
  std::span<const float> truncated_values;  // [T][K] value of the final observation where truncated
  std::span<const float> bootstrap_values;  // [K] value of the observation after the last step, for
                                            //     trajectories still running at the rollout's end
};

// Writes advantages and returns (advantage + value) for every valid (t, k); other entries are 0.
// delta_t = r_t + gamma * V_next - V_t, with V_next = 0 after a terminal step, the final
// observation's value after a truncation, V_{t+1} of the same slot otherwise (or the bootstrap at
// the end of the rollout); A_t = delta_t + gamma * lambda * A_{t+1} within a trajectory.
void ComputeGae(const GaeInputs& in, float gamma, float lambda, std::span<float> advantages,
                std::span<float> returns);

}  // namespace prefmarl
