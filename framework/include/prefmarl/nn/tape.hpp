// Reverse-mode differentiation over batched float32 matrices (rows = samples).
//
// A network is written as forward code: every operation (nn/ops.hpp, nn/recurrent.hpp) computes
// its value at once and, on a training tape, appends a node that knows its inputs and a backward
// function. Tape::Backward() walks the nodes in reverse and accumulates gradients into the inputs
// and, at the leaves, into Parameter::grad. Nothing needs hand-written gradient code as long as it
// is composed of existing operations.
//
// Speed and memory: a Tape keeps its nodes and their buffers across Reset(), and buffers only
// grow, so a computation that repeats with the same shapes (a training step, a rollout step)
// allocates no heap memory once warmed up. An inference tape (Mode::kInference) records no
// backward information and keeps no gradient buffers: the rollout path.
//
// Writing a new operation: compute the output shape, call tape.NewNode(rows, cols, &MyBackward,
// {inputs...}), write the value through tape.Value(out), keep whatever the backward pass needs in
// tape.Aux(out, n) or the node's attributes, and write MyBackward(Tape&, int32_t node) that calls
// tape.AddGrad(input, expression) or adds into tape.GradZeroed(input). Add a one-line gradient
// check for it (nn/gradcheck.hpp). See docs/nn.md.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace prefmarl::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;

// A trainable matrix with its gradient (same shape). Gradients accumulate over Backward() calls
// until zeroed (Adam::ZeroGrad, or grad.setZero()).
struct Parameter {
  std::string name;
  Matrix value;
  Matrix grad;
  void Resize(int rows, int cols);  // value and grad, both zero
};

class Tape;

// A handle to a node of a tape: cheap to copy, valid until the tape's next Reset().
struct Var {
  Tape* tape = nullptr;
  int32_t id = -1;
  bool Valid() const { return tape != nullptr && id >= 0; }
  int rows() const;
  int cols() const;
  MatrixMap value() const;
};

using BackwardFn = void (*)(Tape& tape, int32_t node);

// A tape buffer. Aligned like Eigen's own matrices, so that Eigen splits every reduction over a
// buffer the same way whatever address malloc returned: a computation then gives bitwise the same
// result in every process (a resumed training run equals an uninterrupted one).
using Buffer = std::vector<float, Eigen::aligned_allocator<float>>;

inline constexpr int kMaxNodeInputs = 8;

// One recorded operation. Fields other than the buffers are what backward functions read.
struct Node {
  BackwardFn backward = nullptr;
  int32_t rows = 0, cols = 0;
  float* value = nullptr;
  float* grad = nullptr;
  bool needs_grad = false;
  bool grad_live = false;      // grad holds a value (else it is stale and must be overwritten)
  bool external_grad = false;  // grad is a Parameter's: always accumulated, never overwritten
  int32_t num_inputs = 0;
  std::array<int32_t, kMaxNodeInputs> inputs{};
  std::array<float, 4> attr{};        // operation scalars (clip range, scale, ...)
  std::array<int64_t, 6> int_attr{};  // operation integers (column offset, sequence length, ...)
  std::span<const int32_t> index_a, index_b;  // caller-owned indices (gather, pairs, actions)
  // Grow-only buffers, reused after Reset(): value, gradient, what the backward pass keeps (aux)
  // and what it only needs while it runs (scratch).
  Buffer value_store, grad_store, aux, scratch;
};

class Tape {
 public:
  enum class Mode { kTrain, kInference };
  explicit Tape(Mode mode = Mode::kTrain) : mode_(mode) {}
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  Mode GetMode() const { return mode_; }
  bool Recording() const { return mode_ == Mode::kTrain; }
  // Forgets the nodes but keeps their buffers for the next computation.
  void Reset() { size_ = 0; }
  int32_t Size() const { return size_; }

  // Leaves. Constant() refers to the caller's data without copying it: it must stay unchanged
  // until Backward() is done. Input() gives a tape-owned matrix to fill through Value().
  Var Constant(const float* data, int rows, int cols);
  Var Constant(const Matrix& m) { return Constant(m.data(), static_cast<int>(m.rows()), static_cast<int>(m.cols())); }
  Var Input(int rows, int cols);
  // A parameter; on a training tape its gradient flows into p.grad (resized to match if empty).
  Var Param(Parameter& p);

  // Back-propagates from a 1 x 1 `loss` (seed 1). Throws prefmarl::Error on an inference tape
  // or a loss that is not 1 x 1.
  void Backward(Var loss);

  MatrixMap Value(Var v) { return Value(v.id); }
  MatrixMap Value(int32_t id) {
    Node& n = nodes_[id];
    return MatrixMap(n.value, n.rows, n.cols);
  }
  // Gradient of a node after Backward(); zero when nothing flowed into it.
  MatrixMap Grad(Var v);

  // For operation authors. NewNode appends a node of rows x cols whose value buffer is ready to
  // write; on an inference tape the backward function and gradient buffer are dropped.
  Var NewNode(int rows, int cols, BackwardFn backward, std::initializer_list<Var> inputs);
  Node& GetNode(int32_t id) { return nodes_[id]; }
  Node& GetNode(Var v) { return nodes_[v.id]; }
  // A grow-only scratch buffer of the node, at least `size` floats.
  float* Aux(Var v, std::size_t size);
  bool NeedsGrad(int32_t id) const { return nodes_[id].needs_grad; }
  // The gradient buffer of `id`, zeroed first if it held no value yet: for adding in place.
  MatrixMap GradZeroed(int32_t id);
  // grad(id) += expr, or = expr when it held no value yet. No-op when `id` needs no gradient.
  template <typename Expr>
  void AddGrad(int32_t id, const Expr& expr) {
    Node& n = nodes_[id];
    if (!n.needs_grad) return;
    MatrixMap g(n.grad, n.rows, n.cols);
    if (n.grad_live) {
      g.noalias() += expr;
    } else {
      g.noalias() = expr;
      n.grad_live = true;
    }
  }
  MatrixMap GradOf(int32_t id) {
    Node& n = nodes_[id];
    return MatrixMap(n.grad, n.rows, n.cols);
  }

 private:
  Node& Append();

  Mode mode_;
  std::vector<Node> nodes_;
  int32_t size_ = 0;
};

inline int Var::rows() const { return tape->GetNode(id).rows; }
inline int Var::cols() const { return tape->GetNode(id).cols; }
inline MatrixMap Var::value() const { return tape->Value(id); }

// Threads used by the kernels (matrix products and batch loops): <= 0 means all cores. Results do
// not depend on it beyond float rounding. Not to be called while a computation runs.
void SetNumThreads(int num_threads);
int NumThreads();
// Calls body(begin, end) over a split of [0, n) on the kernels' threads (or on the calling thread
// alone when n * cost_per_item, in flops, is too little to share): for batch work around a
// network pass, such as assembling a minibatch.
void ParallelForImpl(int64_t n, double cost_per_item, const std::function<void(int64_t, int64_t)>& body);
template <typename Body>
void ParallelFor(int64_t n, double cost_per_item, const Body& body) {
  // Captures one reference, so std::function keeps it inline (no heap allocation).
  ParallelForImpl(n, cost_per_item, [&body](int64_t begin, int64_t end) { body(begin, end); });
}
// Runs body(chunk) for chunk in [0, chunks) on the kernels' threads, at most one chunk per thread
// at a time: for independent network passes over parts of a batch. Inside a chunk, the kernels
// and nested ParallelFor / ParallelChunks calls run on that chunk's thread.
void ParallelChunksImpl(int chunks, const std::function<void(int64_t, int64_t)>& body);
template <typename Body>
void ParallelChunks(int chunks, const Body& body) {
  ParallelChunksImpl(chunks, [&body](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) body(static_cast<int>(c));
  });
}

}  // namespace prefmarl::nn
