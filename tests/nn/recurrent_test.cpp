// GRU and LSTM: gradient checks over masked sequences of different lengths, the PyTorch fixture,
// mask semantics and independence of the thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/recurrent.hpp"
#include "test_util.hpp"

namespace prefmarl::nn {
namespace {

using testing::GradientsOk;
using testing::Random;
using Leaves = std::span<const Var>;

constexpr int kSteps = 4, kBatch = 3, kInput = 2, kHidden = 3;

// Sequence 0 runs all steps, 1 ends after 2 steps, 2 skips step 1 (a gap) and ends after 3.
Matrix SequenceMask() {
  Matrix m = Matrix::Ones(kSteps * kBatch, 1);
  m(2 * kBatch + 1, 0) = m(3 * kBatch + 1, 0) = 0.0f;
  m(1 * kBatch + 2, 0) = m(3 * kBatch + 2, 0) = 0.0f;
  return m;
}

TEST(GradCheck, GruSequenceWithMasks) {
  const Matrix mask = SequenceMask();
  Parameter x = Random("x", kSteps * kBatch, kInput, 1), h0 = Random("h0", kBatch, kHidden, 2);
  Parameter w_ih = Random("w_ih", 3 * kHidden, kInput, 3), w_hh = Random("w_hh", 3 * kHidden, kHidden, 4);
  Parameter b_ih = Random("b_ih", 1, 3 * kHidden, 5), b_hh = Random("b_hh", 1, 3 * kHidden, 6);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x, &h0, &w_ih, &w_hh, &b_ih, &b_hh}, [&](Tape& t, Leaves v) {
    return GruSequence(v[0], v[1], v[2], v[3], v[4], v[5], t.Constant(mask), kSteps);
  })));
  // The same without a mask, and one cell step.
  EXPECT_TRUE(GradientsOk(CheckGradients({&x, &h0, &w_ih, &w_hh, &b_ih, &b_hh}, [&](Tape&, Leaves v) {
    return GruSequence(v[0], v[1], v[2], v[3], v[4], v[5], Var{}, kSteps);
  })));
  Parameter x1 = Random("x1", kBatch, kInput, 21);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x1, &h0, &w_ih, &w_hh, &b_ih, &b_hh}, [&](Tape&, Leaves v) {
    return GruCell(v[0], v[1], v[2], v[3], v[4], v[5]);
  })));
}

TEST(GradCheck, LstmSequenceWithMasks) {
  const Matrix mask = SequenceMask();
  Parameter x = Random("x", kSteps * kBatch, kInput, 7), s0 = Random("state0", kBatch, 2 * kHidden, 8);
  Parameter w_ih = Random("w_ih", 4 * kHidden, kInput, 9), w_hh = Random("w_hh", 4 * kHidden, kHidden, 10);
  Parameter b_ih = Random("b_ih", 1, 4 * kHidden, 11), b_hh = Random("b_hh", 1, 4 * kHidden, 12);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x, &s0, &w_ih, &w_hh, &b_ih, &b_hh}, [&](Tape& t, Leaves v) {
    return LstmSequence(v[0], v[1], v[2], v[3], v[4], v[5], t.Constant(mask), kSteps);
  })));
  Parameter x1 = Random("x1", kBatch, kInput, 22);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x1, &s0, &w_ih, &w_hh, &b_ih, &b_hh}, [&](Tape&, Leaves v) {
    return LstmCell(v[0], v[1], v[2], v[3], v[4], v[5]);
  })));
}

// The reward-model shape in miniature: a recurrent module over masked sequences, a head on the
// last state (its first kHidden columns: the GRU state, the LSTM's h), Bradley-Terry over pairs.
template <typename Recurrent>
void ExpectModuleWithHeadGradientsOk(Recurrent& module, int state_cols, uint64_t seed) {
  Mlp head({kHidden, 4, 1}, Activation::kTanh);
  Rng rng(seed);
  module.Init(rng);
  head.Init(rng, 1.0f, 1.0f);
  const Matrix mask = SequenceMask();
  const Matrix state0 = Matrix::Zero(kBatch, state_cols);
  Parameter x = Random("x", kSteps * kBatch, kInput, seed + 1);
  static const std::vector<int32_t> good{0, 2}, poor{1, 1};
  std::vector<Parameter*> leaves = module.Parameters();
  for (Parameter* p : head.Parameters()) leaves.push_back(p);
  leaves.push_back(&x);
  EXPECT_TRUE(GradientsOk(CheckGradients(leaves, [&](Tape& t, Leaves v) {
    const Var states = module.Sequence(t, v.back(), t.Constant(state0), t.Constant(mask), kSteps);
    const Var last = SliceCols(SliceRows(states, (kSteps - 1) * kBatch, kBatch), 0, kHidden);
    return BradleyTerryLoss(head.Forward(t, last), good, poor);
  })));
}

TEST(GradCheck, GruModuleWithTerminalHeadAndBradleyTerry) {
  Gru gru(kInput, kHidden);
  ExpectModuleWithHeadGradientsOk(gru, kHidden, 13);
}

TEST(GradCheck, LstmModuleWithTerminalHeadAndBradleyTerry) {
  Lstm lstm(kInput, kHidden);
  ExpectModuleWithHeadGradientsOk(lstm, 2 * kHidden, 15);
}

// Chrono initialisation: only the update gate's biases change, to log(u) with u log-uniform in
// [1, T], so that with no input the gate keeps most of the state (sigmoid(log u) = u / (1 + u)).
TEST(Recurrent, GruInitMemorySetsOnlyTheUpdateGateBiases) {
  constexpr int kWide = 16, kMemory = 100;
  Gru gru(kInput, kWide);
  Rng rng(21);
  gru.Init(rng);
  std::map<std::string, Matrix> before;
  for (auto& [name, p] : gru.NamedParameters()) before[name] = p->value;
  gru.InitMemory(rng, kMemory);
  double kept = 0.0;
  for (auto& [name, p] : gru.NamedParameters()) {
    for (Eigen::Index k = 0; k < p->value.size(); ++k) {
      const int column = static_cast<int>(k % p->value.cols());
      const bool update_gate_bias = p->value.rows() == 1 && column >= kWide && column < 2 * kWide;
      const float now = p->value.data()[k], was = before[name].data()[k];
      if (!update_gate_bias) {
        EXPECT_EQ(now, was) << name << "[" << k << "]";
      } else if (name == "bias_hh") {
        EXPECT_EQ(now, 0.0f) << name << "[" << k << "]";
      } else {
        EXPECT_GE(now, 0.0f);
        EXPECT_LE(now, std::log(static_cast<float>(kMemory)) + 1e-6f);
        kept += 1.0 / (1.0 + std::exp(-static_cast<double>(now)));
      }
    }
  }
  // E[u / (1 + u)] for log u uniform in [0, log 100] is (log 101 - log 2) / log 100, about 0.85;
  // the usual init gives about 0.5.
  EXPECT_GT(kept / kWide, 0.75);
  EXPECT_THROW(gru.InitMemory(rng, 0), Error);
}

TEST(Recurrent, MaskedStepsPassTheStateThroughAndCarryNoGradient) {
  Gru gru(kInput, kHidden);
  Rng rng(15);
  gru.Init(rng);
  const Matrix mask = SequenceMask();
  Parameter x = Random("x", kSteps * kBatch, kInput, 16);
  Parameter h0 = Random("h0", kBatch, kHidden, 17);
  Tape t;
  const Var states = gru.Sequence(t, t.Param(x), t.Param(h0), t.Constant(mask), kSteps);
  const MatrixMap h = t.Value(states);
  // Sequence 1 ended after step 1: its state at steps 2 and 3 is the step-1 state.
  EXPECT_EQ(h.row(3 * kBatch + 1), h.row(1 * kBatch + 1));
  // Sequence 2 skipped step 1.
  EXPECT_EQ(h.row(1 * kBatch + 2), h.row(0 * kBatch + 2));
  t.Backward(Sum(states));
  EXPECT_TRUE(x.grad.row(2 * kBatch + 1).isZero());
  EXPECT_TRUE(x.grad.row(3 * kBatch + 2).isZero());
  EXPECT_FALSE(x.grad.row(2 * kBatch + 0).isZero());
}

// ---- PyTorch fixture ----

nlohmann::json LoadFixture() {
  std::ifstream in(std::string(PREFMARL_TEST_DATA_DIR) + "/nn/torch_recurrent.json");
  EXPECT_TRUE(in.good()) << "missing tests/data/nn/torch_recurrent.json";
  return nlohmann::json::parse(in);
}

Matrix ToMatrix(const nlohmann::json& a) {
  const auto shape = a.at("shape").get<std::vector<int>>();
  const auto data = a.at("data").get<std::vector<float>>();
  Matrix m(shape.at(0), shape.size() > 1 ? shape[1] : 1);
  for (std::size_t i = 0; i < data.size(); ++i) m.data()[i] = data[i];
  return m;
}

template <typename Cell>
void LoadWeights(Cell& cell, const nlohmann::json& c) {
  for (auto& [name, p] : cell.NamedParameters()) p->value = ToMatrix(c.at(name));
}

void ExpectNear(const Matrix& a, const Matrix& b, float tolerance, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tolerance) << what;
}

TEST(TorchFixture, GruMatchesPyTorch) {
  const nlohmann::json f = LoadFixture();
  const nlohmann::json& c = f.at("gru");
  const int steps = f.at("steps"), batch = f.at("batch");
  const Matrix x = ToMatrix(c.at("x")), h0 = ToMatrix(c.at("h0")), probe = ToMatrix(c.at("probe"));
  Gru gru(static_cast<int>(x.cols()), static_cast<int>(h0.cols()));
  LoadWeights(gru, c);
  ASSERT_EQ(h0.rows(), batch);
  Tape t;
  const Var h = gru.Sequence(t, t.Constant(x), t.Constant(h0), Var{}, steps);
  ExpectNear(t.Value(h), ToMatrix(c.at("h")), 1e-5f, "hidden states");
  t.Backward(Sum(Mul(h, t.Constant(probe))));
  const auto named = gru.NamedParameters();
  ExpectNear(named[0].second->grad, ToMatrix(c.at("grad_weight_ih")), 1e-4f, "grad weight_ih");
  ExpectNear(named[1].second->grad, ToMatrix(c.at("grad_weight_hh")), 1e-4f, "grad weight_hh");
}

TEST(TorchFixture, LstmMatchesPyTorch) {
  const nlohmann::json f = LoadFixture();
  const nlohmann::json& c = f.at("lstm");
  const int steps = f.at("steps"), batch = f.at("batch");
  const Matrix x = ToMatrix(c.at("x")), h0 = ToMatrix(c.at("h0")), c0 = ToMatrix(c.at("c0"));
  const Matrix probe = ToMatrix(c.at("probe"));
  const int hidden = static_cast<int>(h0.cols());
  Lstm lstm(static_cast<int>(x.cols()), hidden);
  LoadWeights(lstm, c);
  Matrix state0(batch, 2 * hidden);
  state0 << h0, c0;
  Tape t;
  const Var states = lstm.Sequence(t, t.Constant(x), t.Constant(state0), Var{}, steps);
  const Matrix all = t.Value(states);
  ExpectNear(all.leftCols(hidden), ToMatrix(c.at("h")), 1e-5f, "hidden states");
  ExpectNear(all.bottomRows(batch).rightCols(hidden), ToMatrix(c.at("c_final")), 1e-5f, "final cell state");
  t.Backward(Sum(Mul(SliceCols(states, 0, hidden), t.Constant(probe))));
  const auto named = lstm.NamedParameters();
  ExpectNear(named[0].second->grad, ToMatrix(c.at("grad_weight_ih")), 1e-4f, "grad weight_ih");
  ExpectNear(named[1].second->grad, ToMatrix(c.at("grad_weight_hh")), 1e-4f, "grad weight_hh");
}

// ---- threads ----

TEST(Threads, ResultsDoNotDependOnThreadCountBeyondRounding) {
  // Large enough that the kernels split rows over threads.
  constexpr int kRows = 256, kSeq = 6;
  Gru gru(16, 32);
  Mlp mlp({32, 64, 1}, Activation::kTanh);
  Rng rng(18);
  gru.Init(rng);
  mlp.Init(rng, 1.0f, 1.0f);
  const Parameter x = Random("x", kSeq * kRows, 16, 19);
  const Matrix h0 = Matrix::Zero(kRows, 32);
  const auto run = [&](int threads, Matrix* grad) {
    SetNumThreads(threads);
    for (Parameter* p : gru.Parameters()) p->grad.setZero();
    Tape t;
    const Var h = gru.Sequence(t, t.Constant(x.value), t.Constant(h0), Var{}, kSeq);
    const Var loss = Mean(mlp.Forward(t, h));
    t.Backward(loss);
    *grad = gru.Parameters()[1]->grad;
    return t.Value(loss)(0, 0);
  };
  Matrix g1, g2;
  const float one = run(1, &g1), two = run(2, &g2);
  SetNumThreads(0);
  EXPECT_NEAR(one, two, 1e-5f * std::abs(one) + 1e-7f);
  EXPECT_LE((g1 - g2).cwiseAbs().maxCoeff(), 1e-5f * g1.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace prefmarl::nn
