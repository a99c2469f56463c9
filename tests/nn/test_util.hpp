// Helpers shared by the NN core tests.
#pragma once

#include <gtest/gtest.h>

#include "prefmarl/core/random.hpp"
#include "prefmarl/nn/gradcheck.hpp"

namespace prefmarl::nn::testing {

// A parameter of rows x cols uniform in [lo, hi), from `seed`.
inline Parameter Random(const std::string& name, int rows, int cols, uint64_t seed, double lo = -1.0, double hi = 1.0) {
  Parameter p;
  p.name = name;
  p.Resize(rows, cols);
  Rng rng(seed);
  for (Eigen::Index i = 0; i < p.value.size(); ++i) p.value.data()[i] = static_cast<float>(rng.Uniform(lo, hi));
  return p;
}

inline ::testing::AssertionResult GradientsOk(const GradCheckResult& r) {
  if (r.ok && r.checked > 0) return ::testing::AssertionSuccess() << r.checked << " elements";
  return ::testing::AssertionFailure() << "gradient check failed over " << r.checked << " elements; worst: " << r.worst;
}

}  // namespace prefmarl::nn::testing
