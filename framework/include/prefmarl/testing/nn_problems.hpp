// Fixed random inputs shared by the NN tests and the NN benchmark (plugins/ippo/ppo_problem.hpp
// builds IPPO's minibatch from them). Header-only: the benchmark program includes it without
// linking the test support library.
#pragma once

#include "prefmarl/core/random.hpp"
#include "prefmarl/nn/tape.hpp"

namespace prefmarl::testing {

// rows x cols uniform in [-1, 1), from `seed`.
inline nn::Matrix RandomMatrix(int rows, int cols, uint64_t seed) {
  Rng rng(seed);
  nn::Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1.0, 1.0));
  return m;
}

}  // namespace prefmarl::testing
