// Finite-difference checks of every operation, module and loss (recurrent cells: recurrent_test;
// the episode-batch layout itself: episode_batch_test).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/episode_batch.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "test_util.hpp"

namespace prefmarl::nn {
namespace {

using testing::GradientsOk;
using testing::Random;
using Leaves = std::span<const Var>;

TEST(GradCheck, DetectsAWrongGradient) {
  // A deliberately wrong backward (claims d/dx = 2 for y = x): the checker must reject it.
  Parameter x = Random("x", 3, 2, 1);
  const auto wrong = [](Leaves v) {
    Tape& t = *v[0].tape;
    const Var out = t.NewNode(v[0].rows(), v[0].cols(), [](Tape& tape, int32_t id) {
      tape.AddGrad(tape.GetNode(id).inputs[0], 2.0f * tape.GradOf(id));
    }, {v[0]});
    t.Value(out) = t.Value(v[0]);
    return out;
  };
  const GradCheckResult r = CheckGradients({&x}, [&](Tape&, Leaves v) { return wrong(v); });
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.worst.find("leaf 'x'"), std::string::npos) << r.worst;
}

TEST(GradCheck, Affine) {
  Parameter x = Random("x", 5, 4, 1), w = Random("w", 3, 4, 2), b = Random("b", 1, 3, 3);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x, &w, &b}, [](Tape&, Leaves v) { return Affine(v[0], v[1], v[2]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&x, &w}, [](Tape&, Leaves v) { return Affine(v[0], v[1], Var{}); })));
}

TEST(GradCheck, AffineActivation) {
  Parameter x = Random("x", 5, 4, 11), w = Random("w", 3, 4, 12), b = Random("b", 1, 3, 13);
  for (Activation a : {Activation::kTanh, Activation::kRelu}) {
    EXPECT_TRUE(GradientsOk(
        CheckGradients({&x, &w, &b}, [a](Tape&, Leaves v) { return AffineActivation(v[0], v[1], v[2], a); })));
  }
  EXPECT_TRUE(GradientsOk(
      CheckGradients({&x, &w}, [](Tape&, Leaves v) { return AffineActivation(v[0], v[1], Var{}, Activation::kTanh); })));
}

// The fused layer is the two operations it stands for, value and gradients.
TEST(GradCheck, AffineActivationEqualsAffineThenActivation) {
  Parameter x = Random("x", 300, 54, 14), w = Random("w", 64, 54, 15), b = Random("b", 1, 64, 16),
            g = Random("g", 300, 64, 17);
  for (Activation a : {Activation::kTanh, Activation::kRelu}) {
    auto run = [&](bool fused) {
      for (Parameter* p : {&x, &w, &b}) p->grad.setZero();
      Tape tape;
      const Var pre = fused ? Var{} : Affine(tape.Param(x), tape.Param(w), tape.Param(b));
      const Var y = fused ? AffineActivation(tape.Param(x), tape.Param(w), tape.Param(b), a)
                          : (a == Activation::kTanh ? Tanh(pre) : Relu(pre));
      tape.Backward(Sum(Mul(y, tape.Constant(g.value))));
      return std::vector<Matrix>{Matrix(tape.Value(y)), x.grad, w.grad, b.grad};
    };
    const auto fused = run(true), separate = run(false);
    for (std::size_t i = 0; i < fused.size(); ++i) EXPECT_TRUE(fused[i].isApprox(separate[i], 1e-5f)) << i;
  }
}

TEST(GradCheck, Activations) {
  Parameter x = Random("x", 4, 5, 4, -2.0, 2.0);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return Tanh(v[0]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return Sigmoid(v[0]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return Exp(v[0]); })));
  Parameter away = Random("x", 4, 5, 5, 0.1, 1.0);
  for (int i = 0; i < away.value.size(); i += 2) away.value.data()[i] *= -1.0f;  // both sides of the kink
  EXPECT_TRUE(GradientsOk(CheckGradients({&away}, [](Tape&, Leaves v) { return Relu(v[0]); })));
}

TEST(GradCheck, Arithmetic) {
  Parameter a = Random("a", 3, 4, 6), b = Random("b", 3, 4, 7);
  EXPECT_TRUE(GradientsOk(CheckGradients({&a, &b}, [](Tape&, Leaves v) { return v[0] + v[1]; })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&a, &b}, [](Tape&, Leaves v) { return v[0] - v[1]; })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&a, &b}, [](Tape&, Leaves v) { return v[0] * v[1]; })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&a}, [](Tape&, Leaves v) { return 2.5f * v[0]; })));
  Parameter c = Random("column", 3, 1, 25);
  EXPECT_TRUE(GradientsOk(CheckGradients({&a, &c}, [](Tape&, Leaves v) { return MulColumn(v[0], v[1]); })));
  // A variable used twice accumulates both contributions.
  EXPECT_TRUE(GradientsOk(CheckGradients({&a}, [](Tape&, Leaves v) { return v[0] * Tanh(v[0]); })));
}

TEST(GradCheck, ColumnsAndRows) {
  Parameter a = Random("a", 3, 2, 8), b = Random("b", 3, 4, 9), c = Random("c", 3, 1, 10);
  EXPECT_TRUE(GradientsOk(CheckGradients({&a, &b, &c}, [](Tape&, Leaves v) { return ConcatCols({v[0], v[1], v[2]}); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&b}, [](Tape&, Leaves v) { return SliceCols(v[0], 1, 2); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&b}, [](Tape&, Leaves v) { return SliceRows(v[0], 1, 2); })));
}

TEST(GradCheck, GatherAndScatter) {
  Parameter x = Random("x", 4, 3, 11);
  static const std::vector<int32_t> index{2, 0, 2, 3, 1, 2};
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return GatherRows(v[0], index); })));
  Parameter e = Random("e", 6, 3, 12);
  EXPECT_TRUE(GradientsOk(CheckGradients({&e}, [](Tape&, Leaves v) { return ScatterAddRows(v[0], index, 5); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&e}, [](Tape&, Leaves v) { return ScatterMeanRows(v[0], index, 5); })));
}

TEST(GradCheck, TanhOfGatheredSumIsTheComposedOpsBitwise) {
  // Rows of 64 like gnn_gru's messages, so that both versions take Eigen's vectorised tanh.
  Parameter a = Random("a", 4, 64, 13), b = Random("b", 7, 64, 14), c = Random("c", 9, 64, 15);
  static const std::vector<int32_t> to{0, 0, 1, 3, 3, 2, 1, 0, 3}, from{6, 1, 2, 0, 5, 5, 4, 3, 6};
  Parameter small_a = Random("a", 4, 2, 16), small_b = Random("b", 6, 2, 17), small_c = Random("c", 5, 2, 18);
  EXPECT_TRUE(GradientsOk(CheckGradients({&small_a, &small_b, &small_c}, [](Tape&, Leaves v) {
    return TanhOfGatheredSum(v[0], std::span(to).first(5), v[1], std::span(from).subspan(1, 5), v[2]);
  })));
  // Value and every gradient equal the unfused expression's exactly (gnn_gru's results did not change).
  std::vector<Matrix> values, grads;
  for (const bool fused : {false, true}) {
    Tape t;
    a.grad.setZero();
    b.grad.setZero();
    c.grad.setZero();
    const Var va = Tanh(t.Param(a)), vb = Tanh(t.Param(b)), vc = Tanh(t.Param(c));  // inputs with gradients of their own
    const Var y = fused ? TanhOfGatheredSum(va, to, vb, from, vc) : Tanh(GatherRows(va, to) + GatherRows(vb, from) + vc);
    const Var weights = t.Constant(c.value.data(), 9, 64);
    t.Backward(Sum(y * weights));
    values.push_back(t.Value(y));
    for (const Parameter* p : {&a, &b, &c}) grads.push_back(p->grad);
  }
  EXPECT_TRUE(values[0] == values[1]);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(grads[k] == grads[k + 3]) << "gradient " << k;
  Tape t;
  const std::vector<int32_t> outside{0, 0, 1, 3, 4, 2, 1, 0, 3};
  EXPECT_THROW(TanhOfGatheredSum(t.Param(a), outside, t.Param(b), from, t.Param(c)), Error);
  EXPECT_THROW(TanhOfGatheredSum(t.Param(a), std::span(to).first(8), t.Param(b), from, t.Param(c)), Error);
}

TEST(GradCheck, Reductions) {
  Parameter x = Random("x", 3, 4, 13);
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return Sum(v[0]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return Mean(v[0]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&x}, [](Tape&, Leaves v) { return RowSum(v[0]); })));
}

TEST(GradCheck, Distributions) {
  Parameter logits = Random("logits", 5, 3, 14, -2.0, 2.0);
  static const std::vector<int32_t> actions{0, 2, 1, 1, 0};
  EXPECT_TRUE(GradientsOk(CheckGradients({&logits}, [](Tape&, Leaves v) { return LogSoftmax(v[0]); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&logits}, [](Tape&, Leaves v) { return CategoricalLogProb(v[0], actions); })));
  EXPECT_TRUE(GradientsOk(CheckGradients({&logits}, [](Tape&, Leaves v) { return CategoricalEntropy(v[0]); })));
}

TEST(GradCheck, Losses) {
  Parameter p = Random("prediction", 4, 2, 18), q = Random("target", 4, 2, 19);
  EXPECT_TRUE(GradientsOk(CheckGradients({&p, &q}, [](Tape&, Leaves v) { return MeanSquaredError(v[0], v[1]); })));
  Parameter s = Random("scores", 6, 1, 20, -3.0, 3.0);
  static const std::vector<int32_t> good{0, 2, 4, 1}, poor{1, 3, 5, 5};
  EXPECT_TRUE(GradientsOk(CheckGradients({&s}, [](Tape&, Leaves v) { return BradleyTerryLoss(v[0], good, poor); })));
  EXPECT_TRUE(
      GradientsOk(CheckGradients({&s}, [](Tape&, Leaves v) { return BradleyTerryLoss(v[0], good, poor, 0.1f); })));
}

// Label smoothing eps: -(1 - eps) log sigmoid(m) - eps log sigmoid(-m), its gradient sigmoid(m) -
// (1 - eps), zero at the margin log((1 - eps) / eps) where the plain loss still pulls.
TEST(Ops, SmoothedBradleyTerryLoss) {
  static const std::vector<int32_t> good{0}, poor{1};
  const auto loss_and_gradient = [](double margin, double eps) {
    Tape t;
    Parameter s;
    s.name = "scores";
    s.Resize(2, 1);
    s.value(0, 0) = static_cast<float>(margin);
    const Var loss = BradleyTerryLoss(t.Param(s), good, poor, static_cast<float>(eps));
    const double value = t.Value(loss)(0, 0);
    t.Backward(loss);
    return std::pair<double, double>(value, s.grad(0, 0));
  };
  const double eps = 0.2, m = 0.7, sigmoid = 1.0 / (1.0 + std::exp(-m));
  const auto [value, gradient] = loss_and_gradient(m, eps);
  EXPECT_NEAR(value, -(1.0 - eps) * std::log(sigmoid) - eps * std::log(1.0 - sigmoid), 1e-6);
  EXPECT_NEAR(gradient, sigmoid - (1.0 - eps), 1e-6);
  const double optimum = std::log((1.0 - eps) / eps);
  EXPECT_NEAR(loss_and_gradient(optimum, eps).second, 0.0, 1e-6);
  EXPECT_LT(loss_and_gradient(optimum, 0.0).second, -0.1);
  // eps 0 is the plain loss's arithmetic, to the bit: softplus(-m) and -sigmoid(-m).
  for (const float margin : {-4.0f, 0.3f, 9.0f}) {
    const auto [plain_value, plain_gradient] = loss_and_gradient(margin, 0.0);
    EXPECT_EQ(static_cast<float>(plain_value),
              static_cast<float>(static_cast<double>(std::max(-margin, 0.0f) + std::log1p(std::exp(-std::abs(margin))))));
    EXPECT_EQ(static_cast<float>(plain_gradient), -1.0f / (1.0f + std::exp(margin)));
  }
  Tape t(Tape::Mode::kInference);
  Matrix scores(2, 1);
  scores << 1.0f, 0.0f;
  EXPECT_THROW(BradleyTerryLoss(t.Constant(scores), good, poor, 0.5f), Error);
}

TEST(GradCheck, EpisodeBatchOperations) {
  // Three agents; episode 0 of 2 steps (agent 2 acts on step 1 only), episode 1 of 4 steps
  // (agent 0 stops after step 1).
  static const std::vector<int8_t> first{0, 1, -1, 2, 0, 1}, second{1, 1, 1, 2, 0, 0, -1, 1, 2, -1, 0, 1};
  EpisodeBatch layout;
  layout.Begin(3);
  layout.Add(2, first);
  layout.Add(4, second);
  layout.Finish();
  Parameter states = Random("states", layout.States() * 3, 3, 26), sequence = Random("sequence", layout.Rows(), 3, 27);
  for (int shift : {0, 1}) {
    EXPECT_TRUE(GradientsOk(
        CheckGradients({&states}, [&](Tape&, Leaves v) { return PackStates(v[0], layout, shift); })));
  }
  EXPECT_TRUE(GradientsOk(CheckGradients({&sequence}, [&](Tape&, Leaves v) { return LastRows(v[0], layout); })));
  // Random values have no ties, so the maximum is differentiable at them.
  EXPECT_TRUE(GradientsOk(CheckGradients({&sequence}, [&](Tape&, Leaves v) { return MaxOverSteps(v[0], layout); })));
}

TEST(Ops, ValuesMatchDefinitions) {
  Tape t(Tape::Mode::kInference);
  Matrix logits(2, 3);
  logits << 1, 2, 3, 0, 0, 0;
  static const std::vector<int32_t> actions{2, 1};
  const Var l = t.Constant(logits);
  const MatrixMap lp = t.Value(CategoricalLogProb(l, actions));
  const double lse = std::log(std::exp(1.0) + std::exp(2.0) + std::exp(3.0));
  EXPECT_NEAR(lp(0, 0), 3.0 - lse, 1e-6);
  EXPECT_NEAR(lp(1, 0), -std::log(3.0), 1e-6);
  EXPECT_NEAR(t.Value(CategoricalEntropy(l))(1, 0), std::log(3.0), 1e-6);
  Matrix scores(2, 1);
  scores << 2.0f, -1.0f;
  static const std::vector<int32_t> good{0}, poor{1};
  EXPECT_NEAR(t.Value(BradleyTerryLoss(t.Constant(scores), good, poor))(0, 0), std::log1p(std::exp(-3.0)), 1e-6);
  Matrix x(2, 2), column(2, 1);
  x << 1, 2, 3, 4;
  column << -2, 0.5f;
  Matrix expected(2, 2);
  expected << -2, -4, 1.5f, 2;
  EXPECT_EQ(Matrix(t.Value(MulColumn(t.Constant(x), t.Constant(column)))), expected);
}

TEST(Tape, InputsAndGradientsOfIntermediates) {
  Tape t;
  const Var in = t.Input(2, 2);
  t.Value(in) << 0.0f, 1.0f, 2.0f, -1.0f;
  Parameter w = Random("w", 2, 2, 24);
  const Var h = Mul(in, t.Param(w));
  t.Backward(Sum(Tanh(h)));
  // d sum(tanh(h)) / dh = 1 - tanh(h)^2; the input itself is a leaf without gradient.
  const Matrix expected = (1.0f - t.Value(h).array().tanh().square()).matrix();
  EXPECT_TRUE(t.Grad(h).isApprox(expected, 1e-6f));
  EXPECT_TRUE(w.grad.isApprox(expected.cwiseProduct(Matrix(t.Value(in))), 1e-6f));
  EXPECT_THROW(t.Grad(in), Error);
  Tape inference(Tape::Mode::kInference);
  const Var p = inference.Param(w);
  EXPECT_THROW(inference.Backward(Sum(p)), Error);
}

TEST(Ops, ShapeMismatchNamesOperationAndShapes) {
  Tape t;
  Matrix a = Matrix::Zero(2, 3), b = Matrix::Zero(3, 2);
  try {
    Add(t.Constant(a), t.Constant(b));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "nn::Add: operands differ in shape: 2 x 3 and 3 x 2");
  }
  static const std::vector<int32_t> bad{0, 5};
  EXPECT_THROW(GatherRows(t.Constant(a), bad), Error);
  try {
    MulColumn(t.Constant(a), t.Constant(b));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "nn::MulColumn: column must be 2 x 1, got 3 x 2");
  }
}

TEST(GradCheck, Mlp) {
  Mlp mlp({3, 5, 2}, Activation::kTanh);
  Rng rng(3);
  mlp.Init(rng, std::sqrt(2.0f), 1.0f);
  Parameter x = Random("x", 4, 3, 21);
  std::vector<Parameter*> leaves = mlp.Parameters();
  leaves.push_back(&x);
  EXPECT_TRUE(GradientsOk(CheckGradients(leaves, [&](Tape& t, Leaves v) { return mlp.Forward(t, v.back()); })));
}

TEST(GradCheck, GraphLayer) {
  // 3 nodes, fully connected without self-loops, with 2 edge features.
  GraphLayer layer(2, 2, {4}, 3, Activation::kTanh, Aggregation::kMean);
  Rng rng(4);
  layer.Init(rng);
  static const std::vector<int32_t> receivers{0, 0, 1, 1, 2, 2}, senders{1, 2, 0, 2, 0, 1};
  Parameter nodes = Random("nodes", 3, 2, 22), edges = Random("edges", 6, 2, 23);
  std::vector<Parameter*> leaves = layer.Parameters();
  leaves.push_back(&nodes);
  leaves.push_back(&edges);
  EXPECT_TRUE(GradientsOk(CheckGradients(leaves, [&](Tape& t, Leaves v) {
    return layer.Forward(t, v[v.size() - 2], v.back(), receivers, senders);
  })));
}

TEST(Modules, NamesShapesAndOrthogonalInit) {
  Mlp mlp({54, 64, 64, 3}, Activation::kTanh);
  Rng rng(5);
  mlp.Init(rng, std::sqrt(2.0f), 0.01f);
  const auto named = mlp.NamedParameters();
  ASSERT_EQ(named.size(), 6u);
  EXPECT_EQ(named[0].first, "layers.0.weight");
  EXPECT_EQ(named[5].first, "layers.2.bias");
  EXPECT_EQ(mlp.ShapeText(), "54-64-64-3/tanh");
  EXPECT_EQ(mlp.NumParameters(), 54 * 64 + 64 + 64 * 64 + 64 + 64 * 3 + 3);
  // Rows of a wide orthogonal weight are orthonormal times the gain.
  const Matrix& w = named[0].second->value;  // 64 x 54: columns orthonormal
  EXPECT_TRUE(((w.transpose() * w) / 2.0f).isApprox(Matrix::Identity(54, 54), 1e-4f));
  const Matrix& head = named[4].second->value;  // 3 x 64: rows orthonormal
  EXPECT_TRUE((head * head.transpose() / (0.01f * 0.01f)).isApprox(Matrix::Identity(3, 3), 1e-4f));
}

}  // namespace
}  // namespace prefmarl::nn
