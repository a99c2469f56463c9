// Adam with per-group learning rates, and global-norm gradient clipping.
//
// Adam follows torch.optim.Adam (bias-corrected moments; epsilon added to the square root of
// the corrected second moment). Its moment buffers are allocated when a group is added, so Step()
// allocates nothing.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

struct AdamOptions {
  // Exponential decay of the first and second moment estimates, in [0, 1).
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  // Added to sqrt(v_hat) in the denominator; PPO implementations commonly use 1e-5.
  float epsilon = 1e-8f;
  // Empty when valid; else names the field, its value and the constraint.
  std::string Validate() const;
};

class Adam {
 public:
  // Throws ConfigError when options are invalid.
  explicit Adam(AdamOptions options = {});

  // Adds parameters trained with `learning_rate` (> 0); returns the group's index.
  int AddGroup(std::span<Parameter* const> parameters, float learning_rate);
  void SetLearningRate(int group, float learning_rate);
  float LearningRate(int group) const { return learning_rates_[group]; }

  // One update of every parameter from its current gradient.
  void Step();
  // Zeroes the gradients of every parameter of every group.
  void ZeroGrad();
  // ClipGradNorm (below) over every parameter of every group; returns the norm before clipping.
  float ClipGradNorm(float max_norm);
  int64_t Steps() const { return steps_; }

  // The moments and step count, for checkpoints that resume exactly (optim_io.cpp). Loading
  // checks that the groups hold parameters of the same shapes, naming the first that differs.
  void SaveState(h5::Group& group) const;
  void LoadState(const h5::Group& group);

 private:
  struct Slot {
    Parameter* parameter;
    Matrix m, v;
    int group;
  };
  AdamOptions options_;
  std::vector<Slot> slots_;
  std::vector<float> learning_rates_;
  int64_t steps_ = 0;
};

// Scales all gradients so that their joint L2 norm is at most max_norm (as
// torch.nn.utils.clip_grad_norm_); returns the norm before clipping.
float ClipGradNorm(std::span<Parameter* const> parameters, float max_norm);

}  // namespace prefmarl::nn
