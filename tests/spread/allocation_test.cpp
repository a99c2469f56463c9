// A step of the spread game allocates nothing when it is not recording: its loops run over the
// batch's arrays, sized once at creation.
#include "prefmarl/testing/testing.hpp"
#include "support/allocation_counter.hpp"

namespace prefmarl {
namespace {

TEST(SpreadAllocation, AWarmedStepAllocatesNothing) {
  testing::LoadPlugin(std::string(PREFMARL_SPREAD_PLUGIN_DIR) + "/prefmarl_spread.so");
  // Episodes of 2 steps, so that the steps measured include the auto-reset of every game.
  auto env = testing::Create<Environment>("spread", "{num_envs: 4, num_threads: 1, max_steps: 2}");
  env->Reset(3);
  std::vector<int32_t> actions(static_cast<std::size_t>(env->Spec().num_envs) * env->Spec().num_learning, 1);
  EXPECT_EQ(testing::AllocationsOfWarmedStep([&] { env->Step(actions); }), 0);
  // The counter counts in this program (else the zero above would prove nothing).
  EXPECT_GE(testing::AllocationsOfWarmedStep([] { delete new std::vector<float>(100); }), 1);
}

}  // namespace
}  // namespace prefmarl
