// Finite-difference gradient checker shared by the tests of every operation, fused cell, module
// and loss (and by plugins that add their own):
//
//   EXPECT_TRUE(CheckGradients({&x, &w}, [](Tape&, std::span<const Var> v) {
//     return Tanh(v[0] * v[1]); }).ok);
//
// The output (any shape) is contracted with fixed random weights to a scalar; the analytic
// gradient of every element of every leaf is compared with a central difference computed on an
// inference tape, summed in double. Keep inputs away from kinks (ReLU at 0, clip boundaries).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {

struct GradCheckOptions {
  // Central-difference step.
  double step = 3e-3;
  // An element passes when |analytic - numeric| <= absolute + relative * max(|analytic|, |numeric|).
  double absolute = 2e-3;
  double relative = 1e-2;
  uint64_t seed = 7;
};

struct GradCheckResult {
  bool ok = true;
  int64_t checked = 0;  // elements compared
  // The worst element: "leaf 'w' [1, 2]: analytic 0.31 vs numeric 0.29".
  std::string worst;
  double worst_excess = 0.0;  // error minus allowance of the worst element (<= 0 when ok)
};

using ForwardFn = std::function<Var(Tape& tape, std::span<const Var> leaves)>;

GradCheckResult CheckGradients(std::span<Parameter* const> leaves, const ForwardFn& forward,
                               const GradCheckOptions& options = {});
inline GradCheckResult CheckGradients(std::initializer_list<Parameter*> leaves, const ForwardFn& forward,
                                      const GradCheckOptions& options = {}) {
  return CheckGradients(std::span<Parameter* const>(leaves.begin(), leaves.size()), forward, options);
}

}  // namespace prefmarl::nn
