// Threaded matrix kernels shared by the operations of the NN core (private to prefmarl_nn).
//
// Rows are split into one contiguous range per thread and multiplied by the kernels of gemm.hpp,
// whose row results do not depend on the split. Reductions over rows (weight gradients) sum one
// partial per thread in thread order, so a result depends on the thread count only through float
// rounding.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {
class Bf16Weight;
}

namespace prefmarl::nn::internal {

// Number of chunks to split `rows` into: one per thread, or 1 when the work (rows x
// flops_per_row) is too small to pay for the hand-off or the caller already runs on one thread of
// a split (ParallelChunks).
int RowChunks(int64_t rows, double flops_per_row);
inline std::pair<int64_t, int64_t> ChunkRange(int64_t rows, int chunks, int index) {
  return {rows * index / chunks, rows * (index + 1) / chunks};
}
// Calls body(begin, end) over a split of [0, rows) into RowChunks(rows, flops_per_row) ranges.
template <typename Body>
void ParallelRows(int64_t rows, double flops_per_row, const Body& body) {
  const int chunks = RowChunks(rows, flops_per_row);
  ParallelChunks(chunks, [&](int c) {
    const auto [begin, end] = ChunkRange(rows, chunks, c);
    if (begin < end) body(begin, end);
  });
}

// A reference to a callable for the duration of a call; unlike std::function it never allocates.
template <typename Signature>
class FunctionRef;
template <typename R, typename... Args>
class FunctionRef<R(Args...)> {
 public:
  template <typename F>
    requires(!std::is_same_v<std::decay_t<F>, FunctionRef>)
  FunctionRef(const F& f)  // NOLINT(google-explicit-constructor): passed like a lambda
      : object_(&f), call_([](const void* o, Args... args) -> R { return (*static_cast<const F*>(o))(args...); }) {}
  R operator()(Args... args) const { return call_(object_, args...); }

 private:
  const void* object_;
  R (*call_)(const void*, Args...);
};

// out (m x n) = a (m x k) * b^T (b is n x k), or += when `accumulate`.
using ConstRef = Eigen::Ref<const Matrix>;  // a matrix or a block with unit inner stride
using MutableRef = Eigen::Ref<Matrix>;
// Serial versions, for code that already runs on one thread of a split.
void SerialABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate);
void SerialAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate);
// Adds the gradient a^T b of a weight (and the column sums of a to its bias) into the gradients of
// w and b, either of which may need none; b_id < 0 means no bias.
void WeightGrads(Tape& tape, const ConstRef& a, const ConstRef& b, int32_t w_id, int32_t b_id, Buffer& scratch);
// Threaded; bias (a row of n, or null) is added to every row when not accumulating.
void ProductABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate, const float* bias = nullptr);
// out (m x n) = a (m x k) * b (k x n), or += when `accumulate`.
void ProductAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate);
// The gradients of a dense layer y = f(a w^T + b) with input a (m x k) and weight w (n x k), in
// blocks of rows that stay in cache: local(begin, count, scratch) returns the gradient at the
// pre-activation for rows [begin, begin + count) (count x n, row stride n), rows it already holds
// or rows it wrote into scratch (room for count x n); with d those rows, grad_a (m x k) = d w (or += with accumulate_a), grad_w (n x k) += d^T a and grad_b (1 x n) +=
// the column sums of d, each only when not null. Per-thread partial sums of grad_w and grad_b
// (in `scratch`) are added in thread order.
struct DenseGrads {
  float* grad_a = nullptr;  // row stride k
  bool accumulate_a = false;
  float* grad_w = nullptr;  // row stride k
  float* grad_b = nullptr;
};
using PreActivationGrad = FunctionRef<const float*(int64_t begin, int64_t count, float* d)>;
void DenseBackward(const ConstRef& a, const ConstRef& w, const PreActivationGrad& local, const DenseGrads& grads,
                   Buffer& scratch);
// Forward of the same layer: out = a w^T + bias (bias may be null), then after(begin, end) on
// each block of rows [begin, end) while it is still in cache (an activation in place).
// `local` and `after` run while other threads read the packed weights in the calling thread's
// panel buffer: they must not start products themselves.
void DenseForward(const ConstRef& a, const ConstRef& w, const float* bias, MutableRef out,
                  FunctionRef<void(int64_t begin, int64_t end)> after);

// Rows [begin, end) of y through `activation`, in place (a fused dense layer's `after`).
inline void ActivateRows(MatrixMap& y, int64_t begin, int64_t end, Activation activation) {
  auto rows = y.middleRows(begin, end - begin).array();
  if (activation == Activation::kTanh) {
    rows = rows.tanh();
  } else {
    rows = rows.max(0.0f);
  }
}

// The bfloat16 forms (nn/bf16.hpp). Throws prefmarl::Error "nn::<op>: ..." unless `tape` is an
// inference tape on a CPU with AVX-512 BF16.
void RequireBf16Inference(const char* op, const Tape& tape);
// out = a w^T + bias (bias may be null) with the products in bfloat16, split over threads when
// `threaded`; then `activation` on the rows when not null.
void Bf16ProductABt(const ConstRef& a, const Bf16Weight& w, MutableRef out, const float* bias, bool threaded,
                    const Activation* activation);

// out (n x k) += a^T (a is m x n) * b (m x k); optionally bias (1 x n) += column sums of a.
// `scratch` holds per-thread partials (grown as needed).
void AccumulateAtB(const ConstRef& a, const ConstRef& b, MutableRef out, float* bias, Buffer& scratch);

inline ConstMatrixMap ConstMap(const float* data, int64_t rows, int64_t cols) {
  return ConstMatrixMap(data, rows, cols);
}
inline ConstMatrixMap ConstMap(const MatrixMap& m) { return ConstMatrixMap(m.data(), m.rows(), m.cols()); }

// Grows `buffer` to at least `size` floats (never shrinks, so steady-state reuse is free).
inline float* Grow(Buffer& buffer, std::size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

}  // namespace prefmarl::nn::internal

namespace prefmarl::nn::internal {

// Marks the gradient of `id` as written and returns whether it already held a value (so a kernel
// adds into it instead of overwriting). Only for ids that need a gradient.
inline bool TakeGrad(Tape& tape, int32_t id) {
  Node& n = tape.GetNode(id);
  const bool had = n.grad_live;
  n.grad_live = true;
  return had;
}

inline ConstMatrixMap ValueOf(Tape& tape, int32_t id) {
  const Node& n = tape.GetNode(id);
  return ConstMatrixMap(n.value, n.rows, n.cols);
}

// out[i] = x[index[i] + offset] (index.size() x cols), a zero row where index[i] < 0; the
// gradient flows back to the rows read. The indices plus offset must lie in x (the caller checks).
Var GatherRowsOrZero(Var x, std::span<const int32_t> index, int32_t offset);

// Throws prefmarl::Error "nn::<op>: <what> ..." for a shape mismatch.
[[noreturn]] void ShapeError(const char* op, const std::string& what);
std::string ShapeText(Var v);

}  // namespace prefmarl::nn::internal
