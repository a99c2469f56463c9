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
#include <string>
#include <vector>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn::internal {

// Number of chunks to split `rows` into: one per thread, or 1 when the work (rows x
// flops_per_row) is too small to pay for the hand-off.
int RowChunks(int64_t rows, double flops_per_row);
inline std::pair<int64_t, int64_t> ChunkRange(int64_t rows, int chunks, int index) {
  return {rows * index / chunks, rows * (index + 1) / chunks};
}
void ParallelChunksImpl(int chunks, const std::function<void(int64_t, int64_t)>& body);
// Runs body(chunk) for chunk in [0, chunks), at most one chunk per thread at a time.
template <typename Body>
void ParallelChunks(int chunks, const Body& body) {
  // Captures one reference, so std::function keeps it inline (no heap allocation).
  ParallelChunksImpl(chunks, [&body](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) body(static_cast<int>(c));
  });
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

// Throws prefmarl::Error "nn::<op>: <what> ..." for a shape mismatch.
[[noreturn]] void ShapeError(const char* op, const std::string& what);
std::string ShapeText(Var v);

}  // namespace prefmarl::nn::internal
