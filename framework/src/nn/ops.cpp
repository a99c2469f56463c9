#include "prefmarl/nn/ops.hpp"

#include <cmath>

#include "kernels.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::nn {

namespace internal {

void ShapeError(const char* op, const std::string& what) { throw Error(std::string("nn::") + op + ": " + what); }

std::string ShapeText(Var v) { return std::to_string(v.rows()) + " x " + std::to_string(v.cols()); }

}  // namespace internal

using internal::ConstMap;
using internal::Grow;
using internal::ParallelRows;
using internal::ShapeError;
using internal::ShapeText;
using internal::TakeGrad;
using internal::ValueOf;

namespace {

void RequireSameShape(const char* op, Var a, Var b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    ShapeError(op, "operands differ in shape: " + ShapeText(a) + " and " + ShapeText(b));
  }
}

void RequireColumn(const char* op, const char* what, Var v, int rows) {
  if (v.cols() != 1 || v.rows() != rows) {
    ShapeError(op, std::string(what) + " must be " + std::to_string(rows) + " x 1, got " + ShapeText(v));
  }
}

void CheckIndices(const char* op, std::span<const int32_t> index, int limit) {
  for (std::size_t i = 0; i < index.size(); ++i) {
    if (index[i] < 0 || index[i] >= limit) {
      ShapeError(op, "index[" + std::to_string(i) + "] = " + std::to_string(index[i]) + " is outside [0, " +
                         std::to_string(limit) + ")");
    }
  }
}

// ---- affine ----

// Gradients of a node with inputs {x, w, b} whose value is activation(x w^T + b), given the
// gradient at the pre-activation block by block (kernels.hpp, DenseBackward).
void DenseLayerBackward(Tape& t, int32_t id, const internal::PreActivationGrad& local) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0], w = n.inputs[1], b = n.inputs[2];
  internal::DenseGrads grads;
  if (t.NeedsGrad(x)) {
    grads.accumulate_a = TakeGrad(t, x);
    grads.grad_a = t.GradOf(x).data();
  }
  if (t.NeedsGrad(w)) grads.grad_w = t.GradZeroed(w).data();
  if (b >= 0 && t.NeedsGrad(b)) grads.grad_b = t.GradZeroed(b).data();
  if (!grads.grad_a && !grads.grad_w && !grads.grad_b) return;
  internal::DenseBackward(ValueOf(t, x), ValueOf(t, w), local, grads, t.GetNode(id).scratch);
}

void AffineBackward(Tape& t, int32_t id) {
  const ConstMatrixMap dy = ConstMap(t.GradOf(id));
  const int64_t cols = dy.cols();
  // The output gradient is the pre-activation gradient: the kernels read it in place.
  DenseLayerBackward(t, id, [&](int64_t begin, int64_t, float*) -> const float* { return dy.data() + begin * cols; });
}

void AffineActivationBackward(Tape& t, int32_t id) {
  const ConstMatrixMap y = ValueOf(t, id), g = ConstMap(t.GradOf(id));
  const auto activation = static_cast<Activation>(t.GetNode(id).attr[0]);
  DenseLayerBackward(t, id, [&](int64_t begin, int64_t count, float* d) -> const float* {
    MatrixMap d_pre(d, count, y.cols());
    const auto out = y.middleRows(begin, count).array();
    const auto grad = g.middleRows(begin, count).array();
    if (activation == Activation::kTanh) {
      d_pre.array() = (1.0f - out.square()) * grad;
    } else {
      d_pre.array() = (out > 0.0f).cast<float>() * grad;
    }
    return d;
  });
}

// ---- elementwise ----

// The row cost that makes an elementwise pass worth splitting over threads.
constexpr double kElementwiseCost = 8.0;

template <typename Forward>
Var Unary(Var x, BackwardFn backward, const Forward& forward) {
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), x.cols(), backward, {x});
  const ConstMatrixMap in = ValueOf(t, x.id);
  MatrixMap y = t.Value(out);
  ParallelRows(in.rows(), kElementwiseCost * in.cols(), [&](int64_t begin, int64_t end) {
    y.middleRows(begin, end - begin).array() = forward(in.middleRows(begin, end - begin).array());
  });
  return out;
}

// Gradient of an elementwise op from its output y, input x and output gradient g.
template <typename Local>
void UnaryBackward(Tape& t, int32_t id, const Local& local) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap y = ValueOf(t, id), in = ValueOf(t, x), g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradOf(x);
  const bool accumulate = TakeGrad(t, x);
  ParallelRows(y.rows(), kElementwiseCost * y.cols(), [&](int64_t begin, int64_t end) {
    const int64_t count = end - begin;
    auto local_grad = local(y.middleRows(begin, count).array(), in.middleRows(begin, count).array()) *
                      g.middleRows(begin, count).array();
    if (accumulate) {
      dx.middleRows(begin, count).array() += local_grad;
    } else {
      dx.middleRows(begin, count).array() = local_grad;
    }
  });
}

void TanhBackward(Tape& t, int32_t id) {
  UnaryBackward(t, id, [](const auto& y, const auto&) { return 1.0f - y.square(); });
}
void ReluBackward(Tape& t, int32_t id) {
  UnaryBackward(t, id, [](const auto&, const auto& x) { return (x > 0.0f).template cast<float>(); });
}
void SigmoidBackward(Tape& t, int32_t id) {
  UnaryBackward(t, id, [](const auto& y, const auto&) { return y * (1.0f - y); });
}
void ExpBackward(Tape& t, int32_t id) {
  UnaryBackward(t, id, [](const auto& y, const auto&) { return y; });
}

void AddBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  const float sign_b = n.attr[0];
  t.AddGrad(n.inputs[0], g);
  t.AddGrad(n.inputs[1], sign_b * g);
}

void MulBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  const int32_t a = n.inputs[0], b = n.inputs[1];
  t.AddGrad(a, g.cwiseProduct(ValueOf(t, b)));
  t.AddGrad(b, g.cwiseProduct(ValueOf(t, a)));
}

void MulColumnBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0], c = n.inputs[1];
  const ConstMatrixMap g = ConstMap(t.GradOf(id)), xv = ValueOf(t, x), cv = ValueOf(t, c);
  const int64_t cols = g.cols();
  if (t.NeedsGrad(x)) {
    MatrixMap dx = t.GradZeroed(x);
    ParallelRows(g.rows(), kElementwiseCost * cols, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) dx.row(r) += cv(r, 0) * g.row(r);
    });
  }
  if (t.NeedsGrad(c)) {
    MatrixMap dc = t.GradZeroed(c);
    ParallelRows(g.rows(), kElementwiseCost * cols, [&](int64_t begin, int64_t end) {
      for (int64_t r = begin; r < end; ++r) dc(r, 0) += g.row(r).dot(xv.row(r));
    });
  }
}

void ScaleBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  t.AddGrad(n.inputs[0], n.attr[0] * ConstMap(t.GradOf(id)));
}

Var AddOrSub(const char* op, Var a, Var b, float sign_b) {
  RequireSameShape(op, a, b);
  Tape& t = *a.tape;
  const Var out = t.NewNode(a.rows(), a.cols(), &AddBackward, {a, b});
  t.GetNode(out).attr[0] = sign_b;
  t.Value(out) = ValueOf(t, a.id) + sign_b * ValueOf(t, b.id);
  return out;
}

// ---- columns and rows ----

void ConcatBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  int offset = 0;
  for (int i = 0; i < n.num_inputs; ++i) {
    const int cols = t.GetNode(n.inputs[i]).cols;
    t.AddGrad(n.inputs[i], g.middleCols(offset, cols));
    offset += cols;
  }
}

// Slice of columns (int_attr[1] = 1) or rows (0) starting at int_attr[0].
void SliceBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  MatrixMap dx = t.GradZeroed(x);
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  if (n.int_attr[1]) {
    dx.middleCols(n.int_attr[0], n.cols) += g;
  } else {
    dx.middleRows(n.int_attr[0], n.rows) += g;
  }
}

Var Slice(const char* op, Var x, bool columns, int begin, int count) {
  const int size = columns ? x.cols() : x.rows();
  if (begin < 0 || count <= 0 || begin + count > size) {
    ShapeError(op, std::string(columns ? "columns [" : "rows [") + std::to_string(begin) + ", " +
                       std::to_string(begin + count) + ") do not lie in " + ShapeText(x));
  }
  Tape& t = *x.tape;
  const Var out = t.NewNode(columns ? x.rows() : count, columns ? count : x.cols(), &SliceBackward, {x});
  t.GetNode(out).int_attr[0] = begin;
  t.GetNode(out).int_attr[1] = columns ? 1 : 0;
  const ConstMatrixMap in = ValueOf(t, x.id);
  if (columns) {
    t.Value(out) = in.middleCols(begin, count);
  } else {
    t.Value(out) = in.middleRows(begin, count);
  }
  return out;
}

// Gather: out[i] = x[index[i] + int_attr[0]], zero where index[i] < 0.
void GatherBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradZeroed(x);
  const int64_t offset = n.int_attr[0];
  for (std::size_t i = 0; i < n.index_a.size(); ++i) {
    if (n.index_a[i] >= 0) dx.row(n.index_a[i] + offset) += g.row(static_cast<int64_t>(i));
  }
}

// out[k] = tanh(a[index_a[k]] + b[index_b[k]] + c[k]); index_a / index_b kept in the node.
void TanhOfGatheredSumBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t a = n.inputs[0], b = n.inputs[1], c = n.inputs[2];
  const ConstMatrixMap y = ValueOf(t, id), g = ConstMap(t.GradOf(id));
  const int64_t rows = y.rows(), cols = y.cols();
  MatrixMap d_pre(Grow(t.GetNode(id).scratch, static_cast<std::size_t>(rows * cols)), rows, cols);
  ParallelRows(rows, kElementwiseCost * cols, [&](int64_t begin, int64_t end) {
    d_pre.middleRows(begin, end - begin).array() =
        (1.0f - y.middleRows(begin, end - begin).array().square()) * g.middleRows(begin, end - begin).array();
  });
  if (t.NeedsGrad(c)) t.AddGrad(c, d_pre);
  for (const auto& [input, index] : {std::pair{a, n.index_a}, std::pair{b, n.index_b}}) {
    if (!t.NeedsGrad(input)) continue;
    MatrixMap dx = t.GradZeroed(input);
    for (int64_t k = 0; k < rows; ++k) dx.row(index[k]) += d_pre.row(k);
  }
}

// Scatter (sum, or mean when attr[0] != 0 using the counts kept in aux).
void ScatterBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradOf(x);
  const bool accumulate = TakeGrad(t, x);
  const bool mean = n.attr[0] != 0.0f;
  for (std::size_t i = 0; i < n.index_a.size(); ++i) {
    const int32_t target = n.index_a[i];
    const float scale = mean ? 1.0f / n.aux[target] : 1.0f;
    if (accumulate) {
      dx.row(static_cast<int64_t>(i)) += scale * g.row(target);
    } else {
      dx.row(static_cast<int64_t>(i)) = scale * g.row(target);
    }
  }
}

Var Scatter(const char* op, Var x, std::span<const int32_t> index, int num_rows, bool mean) {
  if (static_cast<int>(index.size()) != x.rows()) {
    ShapeError(op, "index has " + std::to_string(index.size()) + " entries for " + std::to_string(x.rows()) + " rows");
  }
  CheckIndices(op, index, num_rows);
  Tape& t = *x.tape;
  const Var out = t.NewNode(num_rows, x.cols(), &ScatterBackward, {x});
  Node& n = t.GetNode(out);
  n.index_a = index;
  n.attr[0] = mean ? 1.0f : 0.0f;
  MatrixMap y = t.Value(out);
  y.setZero();
  const ConstMatrixMap in = ValueOf(t, x.id);
  for (std::size_t i = 0; i < index.size(); ++i) y.row(index[i]) += in.row(static_cast<int64_t>(i));
  if (mean) {
    Eigen::Map<Eigen::VectorXf> counts(t.Aux(out, num_rows), num_rows);
    counts.setZero();
    for (const int32_t target : index) counts[target] += 1.0f;
    for (int r = 0; r < num_rows; ++r) {
      if (counts[r] > 0.0f) y.row(r) /= counts[r];
    }
  }
  return out;
}

// ---- reductions ----

void SumBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  const Node& xn = t.GetNode(x);
  const float g = t.GradOf(id)(0, 0) * n.attr[0];
  t.AddGrad(x, Matrix::Constant(xn.rows, xn.cols, g));
}

void RowSumBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  t.AddGrad(x, ConstMap(t.GradOf(id)).replicate(1, t.GetNode(x).cols));
}

Var SumScaled(Var x, float scale) {
  Tape& t = *x.tape;
  const Var out = t.NewNode(1, 1, &SumBackward, {x});
  t.GetNode(out).attr[0] = scale;
  t.Value(out)(0, 0) = scale * ValueOf(t, x.id).sum();
  return out;
}

// ---- distributions ----

// Calls fn(r) for every row, split over threads when the rows are worth it (each row's result
// is computed alone, so it does not depend on the split).
template <typename Fn>
void ForEachRow(int64_t rows, double cost_per_row, const Fn& fn) {
  ParallelRows(rows, cost_per_row, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) fn(r);
  });
}

// The cost of one exp or log in the units of ParallelRows (flops).
constexpr double kTranscendentalCost = 20.0;
double RowCost(int64_t cols) { return kTranscendentalCost * static_cast<double>(cols + 1); }

float LogSumExp(const float* row, int64_t cols) {
  float top = row[0];
  for (int64_t c = 1; c < cols; ++c) top = std::max(top, row[c]);
  float total = 0.0f;
  for (int64_t c = 0; c < cols; ++c) total += std::exp(row[c] - top);
  return top + std::log(total);
}

// Row-wise log-sum-exp into `lse` (n floats).
void RowLogSumExp(const ConstMatrixMap& logits, float* lse) {
  const int64_t cols = logits.cols();
  ForEachRow(logits.rows(), RowCost(cols), [&](int64_t r) { lse[r] = LogSumExp(logits.data() + r * cols, cols); });
}

void LogSoftmaxBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap y = ValueOf(t, id), g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradZeroed(x);
  const int64_t cols = y.cols();
  // dx = g - softmax * rowsum(g)
  ForEachRow(y.rows(), RowCost(cols), [&](int64_t r) {
    const float* gr = g.data() + r * cols;
    const float* yr = y.data() + r * cols;
    float* d = dx.data() + r * cols;
    float total = 0.0f;
    for (int64_t c = 0; c < cols; ++c) total += gr[c];
    for (int64_t c = 0; c < cols; ++c) d[c] += gr[c] - std::exp(yr[c]) * total;
  });
}

void CategoricalLogProbBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap logits = ValueOf(t, x), g = ConstMap(t.GradOf(id));
  MatrixMap dx = t.GradZeroed(x);
  const float* lse = n.aux.data();
  const int64_t cols = logits.cols();
  ForEachRow(logits.rows(), RowCost(cols), [&](int64_t r) {
    const float* lr = logits.data() + r * cols;
    float* d = dx.data() + r * cols;
    for (int64_t c = 0; c < cols; ++c) d[c] -= g(r, 0) * std::exp(lr[c] - lse[r]);
    d[n.index_a[r]] += g(r, 0);
  });
}

void EntropyBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t x = n.inputs[0];
  if (!t.NeedsGrad(x)) return;
  const ConstMatrixMap logits = ValueOf(t, x), g = ConstMap(t.GradOf(id)), h = ValueOf(t, id);
  MatrixMap dx = t.GradZeroed(x);
  const float* lse = n.aux.data();
  const int64_t cols = logits.cols();
  // dH/dx_j = -p_j (log p_j + H)
  ForEachRow(logits.rows(), RowCost(cols), [&](int64_t r) {
    const float* lr = logits.data() + r * cols;
    float* d = dx.data() + r * cols;
    for (int64_t c = 0; c < cols; ++c) {
      const float log_p = lr[c] - lse[r];
      d[c] -= g(r, 0) * std::exp(log_p) * (log_p + h(r, 0));
    }
  });
}

// ---- losses ----

void MseBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t p = n.inputs[0], q = n.inputs[1];
  const float scale = 2.0f * t.GradOf(id)(0, 0) / static_cast<float>(t.GetNode(p).rows * t.GetNode(p).cols);
  const auto diff = ValueOf(t, p) - ValueOf(t, q);
  t.AddGrad(p, scale * diff);
  t.AddGrad(q, -scale * diff);
}

void BradleyTerryBackward(Tape& t, int32_t id) {
  const Node& n = t.GetNode(id);
  const int32_t s = n.inputs[0];
  if (!t.NeedsGrad(s)) return;
  const ConstMatrixMap scores = ValueOf(t, s);
  MatrixMap ds = t.GradZeroed(s);
  const float scale = t.GradOf(id)(0, 0) / static_cast<float>(n.index_a.size());
  for (std::size_t k = 0; k < n.index_a.size(); ++k) {
    const float margin = scores(n.index_a[k], 0) - scores(n.index_b[k], 0);
    // d/dm softplus(-m) = -sigmoid(-m); label smoothing adds d/dm eps m = eps.
    float d = -scale / (1.0f + std::exp(margin));
    if (n.attr[0] != 0.0f) d += scale * n.attr[0];
    ds(n.index_a[k], 0) += d;
    ds(n.index_b[k], 0) -= d;
  }
}

}  // namespace

namespace {
void CheckAffineShapes(const char* op, Var x, Var w, Var b) {
  if (x.cols() != w.cols()) {
    ShapeError(op, "input " + ShapeText(x) + " does not match weight " + ShapeText(w) + " (out x in)");
  }
  if (b.Valid() && (b.rows() != 1 || b.cols() != w.rows())) {
    ShapeError(op, "bias must be 1 x " + std::to_string(w.rows()) + ", got " + ShapeText(b));
  }
}
const float* BiasData(Tape& t, Var b) { return b.Valid() ? ValueOf(t, b.id).data() : nullptr; }
}  // namespace

Var Affine(Var x, Var w, Var b) {
  CheckAffineShapes("Affine", x, w, b);
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), w.rows(), &AffineBackward, {x, w, b});
  internal::ProductABt(ValueOf(t, x.id), ValueOf(t, w.id), t.Value(out), false, BiasData(t, b));
  return out;
}

const char* ToString(Activation activation) { return activation == Activation::kTanh ? "tanh" : "relu"; }

Activation ActivationFromString(const std::string& text) {
  if (text == "tanh") return Activation::kTanh;
  if (text == "relu") return Activation::kRelu;
  throw ConfigError("unknown activation '" + text + "'; expected one of: tanh, relu");
}

Var AffineActivation(Var x, Var w, Var b, Activation activation) {
  CheckAffineShapes("AffineActivation", x, w, b);
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), w.rows(), &AffineActivationBackward, {x, w, b});
  t.GetNode(out).attr[0] = static_cast<float>(activation);
  MatrixMap y = t.Value(out);
  internal::DenseForward(ValueOf(t, x.id), ValueOf(t, w.id), BiasData(t, b), y,
                         [&](int64_t begin, int64_t end) { internal::ActivateRows(y, begin, end, activation); });
  return out;
}

Var Tanh(Var x) {
  return Unary(x, &TanhBackward, [](const auto& a) { return a.tanh(); });
}
Var Relu(Var x) {
  return Unary(x, &ReluBackward, [](const auto& a) { return a.max(0.0f); });
}
Var Sigmoid(Var x) {
  return Unary(x, &SigmoidBackward, [](const auto& a) { return a.logistic(); });
}
Var Exp(Var x) {
  return Unary(x, &ExpBackward, [](const auto& a) { return a.exp(); });
}

Var Add(Var a, Var b) { return AddOrSub("Add", a, b, 1.0f); }
Var Sub(Var a, Var b) { return AddOrSub("Sub", a, b, -1.0f); }

Var Mul(Var a, Var b) {
  RequireSameShape("Mul", a, b);
  Tape& t = *a.tape;
  const Var out = t.NewNode(a.rows(), a.cols(), &MulBackward, {a, b});
  t.Value(out) = ValueOf(t, a.id).cwiseProduct(ValueOf(t, b.id));
  return out;
}

Var MulColumn(Var x, Var column) {
  RequireColumn("MulColumn", "column", column, x.rows());
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), x.cols(), &MulColumnBackward, {x, column});
  const ConstMatrixMap in = ValueOf(t, x.id), c = ValueOf(t, column.id);
  MatrixMap y = t.Value(out);
  ParallelRows(in.rows(), kElementwiseCost * in.cols(), [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) y.row(r) = c(r, 0) * in.row(r);
  });
  return out;
}

Var Scale(Var x, float factor) {
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), x.cols(), &ScaleBackward, {x});
  t.GetNode(out).attr[0] = factor;
  t.Value(out) = factor * ValueOf(t, x.id);
  return out;
}

Var ConcatCols(std::initializer_list<Var> parts) {
  if (parts.size() == 0) ShapeError("ConcatCols", "no parts");
  const Var first = *parts.begin();
  int cols = 0;
  for (const Var& p : parts) {
    if (p.rows() != first.rows()) {
      ShapeError("ConcatCols", "parts differ in rows: " + ShapeText(first) + " and " + ShapeText(p));
    }
    cols += p.cols();
  }
  Tape& t = *first.tape;
  const Var out = t.NewNode(first.rows(), cols, &ConcatBackward, parts);
  MatrixMap y = t.Value(out);
  int offset = 0;
  for (const Var& p : parts) {
    y.middleCols(offset, p.cols()) = ValueOf(t, p.id);
    offset += p.cols();
  }
  return out;
}

Var SliceCols(Var x, int begin, int count) { return Slice("SliceCols", x, true, begin, count); }
Var SliceRows(Var x, int begin, int count) { return Slice("SliceRows", x, false, begin, count); }

namespace internal {

Var GatherRowsOrZero(Var x, std::span<const int32_t> index, int32_t offset) {
  Tape& t = *x.tape;
  const Var out = t.NewNode(static_cast<int>(index.size()), x.cols(), &GatherBackward, {x});
  t.GetNode(out).index_a = index;
  t.GetNode(out).int_attr[0] = offset;
  MatrixMap y = t.Value(out);
  const ConstMatrixMap in = ValueOf(t, x.id);
  ParallelRows(y.rows(), static_cast<double>(y.cols()), [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      if (index[i] >= 0) {
        y.row(i) = in.row(index[i] + offset);
      } else {
        y.row(i).setZero();
      }
    }
  });
  return out;
}

}  // namespace internal

Var GatherRows(Var x, std::span<const int32_t> index) {
  CheckIndices("GatherRows", index, x.rows());
  return internal::GatherRowsOrZero(x, index, 0);
}

Var TanhOfGatheredSum(Var a, std::span<const int32_t> index_a, Var b, std::span<const int32_t> index_b, Var c) {
  const char* op = "TanhOfGatheredSum";
  if (a.cols() != c.cols() || b.cols() != c.cols() || static_cast<int>(index_a.size()) != c.rows() ||
      static_cast<int>(index_b.size()) != c.rows()) {
    ShapeError(op, "a " + ShapeText(a) + " and b " + ShapeText(b) + " gathered by " + std::to_string(index_a.size()) +
                       " and " + std::to_string(index_b.size()) + " indices do not match c " + ShapeText(c));
  }
  CheckIndices(op, index_a, a.rows());
  CheckIndices(op, index_b, b.rows());
  Tape& t = *c.tape;
  const Var out = t.NewNode(c.rows(), c.cols(), &TanhOfGatheredSumBackward, {a, b, c});
  t.GetNode(out).index_a = index_a;
  t.GetNode(out).index_b = index_b;
  MatrixMap y = t.Value(out);
  const ConstMatrixMap av = ValueOf(t, a.id), bv = ValueOf(t, b.id), cv = ValueOf(t, c.id);
  ParallelRows(y.rows(), 2.0 * kElementwiseCost * y.cols(), [&](int64_t begin, int64_t end) {
    for (int64_t k = begin; k < end; ++k) y.row(k) = av.row(index_a[k]) + bv.row(index_b[k]) + cv.row(k);
    y.middleRows(begin, end - begin).array() = y.middleRows(begin, end - begin).array().tanh();
  });
  return out;
}

Var ScatterAddRows(Var x, std::span<const int32_t> index, int num_rows) {
  return Scatter("ScatterAddRows", x, index, num_rows, false);
}

Var ScatterMeanRows(Var x, std::span<const int32_t> index, int num_rows) {
  return Scatter("ScatterMeanRows", x, index, num_rows, true);
}

Var Sum(Var x) { return SumScaled(x, 1.0f); }
Var Mean(Var x) { return SumScaled(x, 1.0f / static_cast<float>(x.rows() * x.cols())); }

Var RowSum(Var x) {
  Tape& t = *x.tape;
  const Var out = t.NewNode(x.rows(), 1, &RowSumBackward, {x});
  t.Value(out) = ValueOf(t, x.id).rowwise().sum();
  return out;
}

Var LogSoftmax(Var logits) {
  Tape& t = *logits.tape;
  const Var out = t.NewNode(logits.rows(), logits.cols(), &LogSoftmaxBackward, {logits});
  const ConstMatrixMap x = ValueOf(t, logits.id);
  float* lse = t.Aux(out, logits.rows());
  RowLogSumExp(x, lse);
  t.Value(out) = x.colwise() - Eigen::Map<const Eigen::VectorXf>(lse, logits.rows());
  return out;
}

Var CategoricalLogProb(Var logits, std::span<const int32_t> actions) {
  if (static_cast<int>(actions.size()) != logits.rows()) {
    ShapeError("CategoricalLogProb", std::to_string(actions.size()) + " actions for logits " + ShapeText(logits));
  }
  CheckIndices("CategoricalLogProb", actions, logits.cols());
  Tape& t = *logits.tape;
  const Var out = t.NewNode(logits.rows(), 1, &CategoricalLogProbBackward, {logits});
  t.GetNode(out).index_a = actions;
  const ConstMatrixMap x = ValueOf(t, logits.id);
  float* lse = t.Aux(out, logits.rows());
  RowLogSumExp(x, lse);
  MatrixMap y = t.Value(out);
  ForEachRow(x.rows(), 1.0, [&](int64_t r) { y(r, 0) = x(r, actions[r]) - lse[r]; });
  return out;
}

Var CategoricalEntropy(Var logits) {
  Tape& t = *logits.tape;
  const Var out = t.NewNode(logits.rows(), 1, &EntropyBackward, {logits});
  const ConstMatrixMap x = ValueOf(t, logits.id);
  float* lse = t.Aux(out, logits.rows());
  RowLogSumExp(x, lse);
  MatrixMap y = t.Value(out);
  const int64_t cols = x.cols();
  ForEachRow(x.rows(), RowCost(cols), [&](int64_t r) {
    float entropy = 0.0f;
    for (int64_t c = 0; c < cols; ++c) {
      const float log_p = x(r, c) - lse[r];
      entropy -= std::exp(log_p) * log_p;
    }
    y(r, 0) = entropy;
  });
  return out;
}

Var MeanSquaredError(Var prediction, Var target) {
  RequireSameShape("MeanSquaredError", prediction, target);
  Tape& t = *prediction.tape;
  const Var out = t.NewNode(1, 1, &MseBackward, {prediction, target});
  t.Value(out)(0, 0) = (ValueOf(t, prediction.id) - ValueOf(t, target.id)).squaredNorm() /
                       static_cast<float>(prediction.rows() * prediction.cols());
  return out;
}

Var BradleyTerryLoss(Var scores, std::span<const int32_t> good, std::span<const int32_t> poor, float label_smoothing) {
  if (scores.cols() != 1) ShapeError("BradleyTerryLoss", "scores must be n x 1, got " + ShapeText(scores));
  if (!(label_smoothing >= 0.0f && label_smoothing < 0.5f)) {
    ShapeError("BradleyTerryLoss", "label_smoothing must lie in [0, 0.5), got " + std::to_string(label_smoothing));
  }
  if (good.size() != poor.size() || good.empty()) {
    ShapeError("BradleyTerryLoss", "good and poor must be equally long and non-empty, got " +
                                       std::to_string(good.size()) + " and " + std::to_string(poor.size()));
  }
  CheckIndices("BradleyTerryLoss", good, scores.rows());
  CheckIndices("BradleyTerryLoss", poor, scores.rows());
  Tape& t = *scores.tape;
  const Var out = t.NewNode(1, 1, &BradleyTerryBackward, {scores});
  Node& n = t.GetNode(out);
  n.index_a = good;
  n.index_b = poor;
  n.attr[0] = label_smoothing;
  const ConstMatrixMap s = ValueOf(t, scores.id);
  double total = 0.0;
  for (std::size_t k = 0; k < good.size(); ++k) {
    const float margin = s(good[k], 0) - s(poor[k], 0);
    // softplus(-m), stable for large |m|
    total += std::max(-margin, 0.0f) + std::log1p(std::exp(-std::abs(margin)));
    if (label_smoothing != 0.0f) total += label_smoothing * margin;
  }
  t.Value(out)(0, 0) = static_cast<float>(total / static_cast<double>(good.size()));
  return out;
}

}  // namespace prefmarl::nn
