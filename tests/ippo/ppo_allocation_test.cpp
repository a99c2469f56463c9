// A warmed-up PPO minibatch step of IPPO (forward, backward, clipping, Adam) allocates no heap
// memory, counted by replacing malloc (support/allocation_counter.hpp).
#include <gtest/gtest.h>

#include <vector>

#include "ppo_problem.hpp"
#include "support/allocation_counter.hpp"

namespace prefmarl::ippo {
namespace {

TEST(PpoAllocation, WarmedPpoStepAllocatesNothing) {
  // 1024 rows: enough for the kernels to split over threads.
  prefmarl::testing::PpoProblem ppo(1024);
  EXPECT_EQ(prefmarl::testing::AllocationsOfWarmedStep([&] { ppo.Step(); }), 0);
  // The counter counts in this program (else the zero above would prove nothing).
  EXPECT_GE(prefmarl::testing::AllocationsOfWarmedStep([] { delete new std::vector<float>(100); }), 1);
}

}  // namespace
}  // namespace prefmarl::ippo
