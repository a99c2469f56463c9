// A warmed-up training step (forward, backward, clipping, Adam) and an inference step allocate no
// heap memory. The program replaces malloc and friends (glibc lets an executable interpose them),
// so allocations by Eigen, the standard library and the worker threads are all counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/optim.hpp"
#include "prefmarl/nn/ppo.hpp"
#include "support/nn_problems.hpp"

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
// Not inlined, so that `break CountedAllocation` in gdb shows where an unexpected one comes from.
[[gnu::noinline]] void CountedAllocation() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
void Count() {
  if (g_counting.load(std::memory_order_relaxed)) CountedAllocation();
}
}  // namespace

extern "C" {
void* malloc(size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  Count();
  return __libc_calloc(count, size);
}
void* realloc(void* p, size_t size) {
  Count();
  return __libc_realloc(p, size);
}
void* memalign(size_t alignment, size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  Count();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}

namespace prefmarl::nn {
namespace {

using prefmarl::testing::RandomMatrix;

// Allocations made by `step` on its third run (the first two warm the buffers up).
template <typename Step>
long AllocationsOfWarmedStep(const Step& step) {
  step();
  step();
  g_allocations = 0;
  g_counting = true;
  step();
  g_counting = false;
  return g_allocations.load();
}

TEST(Allocation, CountsAnAllocation) {
  // The counter itself works (else the zero below would prove nothing).
  g_allocations = 0;
  g_counting = true;
  std::vector<float>* v = new std::vector<float>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(Allocation, WarmedPpoStepAllocatesNothing) {
  // 1024 rows: enough for the kernels to split over threads.
  prefmarl::testing::PpoProblem ppo(1024);
  auto& actor = ppo.actor;
  const auto step = [&] { ppo.Step(); };
  EXPECT_EQ(AllocationsOfWarmedStep(step), 0);
  // The rollout path: an inference tape.
  Tape rollout(Tape::Mode::kInference);
  const Matrix batch = RandomMatrix(1250, 54, 6);
  const auto act = [&] {
    rollout.Reset();
    actor.Forward(rollout, rollout.Constant(batch));
  };
  EXPECT_EQ(AllocationsOfWarmedStep(act), 0);
}

TEST(Allocation, WarmedRewardModelStepAllocatesNothing) {
  constexpr int kSteps = 20, kBatch = 64, kInput = 12, kHidden = 32, kNodes = 10;
  GraphLayer graph(6, 2, {16}, kInput, Activation::kRelu, Aggregation::kSum);
  Gru gru(kInput, kHidden);
  Lstm lstm(kInput, kHidden);
  Mlp head({kHidden, 16, 1}, Activation::kTanh);
  Rng rng(7);
  graph.Init(rng);
  gru.Init(rng);
  lstm.Init(rng);
  head.Init(rng, 1.0f, 1.0f);
  std::vector<Parameter*> params = graph.Parameters();
  for (Module* m : std::vector<Module*>{&gru, &lstm, &head}) {
    for (Parameter* p : m->Parameters()) params.push_back(p);
  }
  Adam adam;
  adam.AddGroup(params, 1e-3f);
  // One graph of kNodes entities per (step, sequence); its node rows are the sequence's inputs.
  const int graphs = kSteps * kBatch / kNodes;
  std::vector<int32_t> receivers, senders;
  for (int g = 0; g < graphs; ++g) {
    for (int i = 0; i < kNodes; ++i) {
      for (int j = 0; j < kNodes; ++j) {
        if (i == j) continue;
        receivers.push_back(g * kNodes + i);
        senders.push_back(g * kNodes + j);
      }
    }
  }
  const Matrix nodes = RandomMatrix(kSteps * kBatch, 6, 8);
  const Matrix edges = RandomMatrix(static_cast<int>(receivers.size()), 2, 9);
  Matrix mask = Matrix::Ones(kSteps * kBatch, 1);
  for (int b = 0; b < kBatch; b += 3) mask.bottomRows((kSteps / 2) * kBatch).row(b).setZero();
  const Matrix h0 = Matrix::Zero(kBatch, kHidden), s0 = Matrix::Zero(kBatch, 2 * kHidden);
  std::vector<int32_t> good, poor;
  for (int b = 0; b + 1 < kBatch; b += 2) {
    good.push_back(b);
    poor.push_back(b + 1);
  }
  Tape tape;
  const auto step = [&] {
    tape.Reset();
    adam.ZeroGrad();
    const Var x = graph.Forward(tape, tape.Constant(nodes), tape.Constant(edges), receivers, senders);
    const Var m = tape.Constant(mask);
    const Var h = gru.Sequence(tape, x, tape.Constant(h0), m, kSteps);
    const Var s = lstm.Sequence(tape, x, tape.Constant(s0), m, kSteps);
    const Var last = SliceRows(h, (kSteps - 1) * kBatch, kBatch) +
                     SliceCols(SliceRows(s, (kSteps - 1) * kBatch, kBatch), 0, kHidden);
    tape.Backward(BradleyTerryLoss(head.Forward(tape, last), good, poor));
    adam.Step();
  };
  EXPECT_EQ(AllocationsOfWarmedStep(step), 0);
  // Online use: one GRU step per environment step, inference only.
  Tape online(Tape::Mode::kInference);
  const Matrix xt = RandomMatrix(1250, kInput, 10);
  Matrix state = Matrix::Zero(1250, kHidden);
  const auto observe = [&] {
    online.Reset();
    state = online.Value(gru.Step(online, online.Constant(xt), online.Constant(state)));
  };
  EXPECT_EQ(AllocationsOfWarmedStep(observe), 0);
}

}  // namespace
}  // namespace prefmarl::nn
