#include "prefmarl/core/gae.hpp"

#include "prefmarl/core/error.hpp"

namespace prefmarl {

void ComputeGae(const GaeInputs& in, float gamma, float lambda, std::span<float> advantages,
                std::span<float> returns) {
  const std::size_t total = static_cast<std::size_t>(in.steps) * in.slots;
  if (in.rewards.size() != total || in.values.size() != total || in.valid.size() != total ||
      in.terminal.size() != total || in.truncated.size() != total || in.truncated_values.size() != total ||
      in.bootstrap_values.size() != static_cast<std::size_t>(in.slots) || advantages.size() != total ||
      returns.size() != total) {
    throw Error("ComputeGae: array sizes do not match steps x slots");
  }
  for (int k = 0; k < in.slots; ++k) {
    float next_advantage = 0.0f;
    float next_value = in.bootstrap_values[k];
    for (int t = in.steps - 1; t >= 0; --t) {
      const std::size_t i = static_cast<std::size_t>(t) * in.slots + k;
      if (!in.valid[i]) {
        // A gap (dead agent, or between episodes): nothing flows across it.
        advantages[i] = 0.0f;
        returns[i] = 0.0f;
        next_advantage = 0.0f;
        next_value = 0.0f;
        continue;
      }
      float future_value;
      float carry;
      if (in.terminal[i]) {
        future_value = 0.0f;
        carry = 0.0f;
      } else if (in.truncated[i]) {
        future_value = in.truncated_values[i];
        carry = 0.0f;
      } else {
        future_value = next_value;
        carry = 1.0f;
      }
      const float delta = in.rewards[i] + gamma * future_value - in.values[i];
      const float advantage = delta + gamma * lambda * carry * next_advantage;
      advantages[i] = advantage;
      returns[i] = advantage + in.values[i];
      next_advantage = advantage;
      next_value = in.values[i];
    }
  }
}

}  // namespace prefmarl
