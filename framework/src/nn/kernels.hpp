// Threaded matrix kernels shared by the operations of the NN core (private to prefmarl_nn).
//
// Rows are split into one contiguous range per thread; inside a range, products run in blocks of
// at most kRowBlock rows so that Eigen's packing buffers stay on the stack (no heap allocation).
// Reductions over rows (weight gradients) sum one partial per thread in thread order, so a result
// depends on the thread count only through float rounding.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn::internal {

inline constexpr int64_t kRowBlock = 512;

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
void ProductABt(ConstMatrixMap a, ConstMatrixMap b, MatrixMap out, bool accumulate);
// out (m x n) = a (m x k) * b (k x n), or += when `accumulate`.
void ProductAB(ConstMatrixMap a, ConstMatrixMap b, MatrixMap out, bool accumulate);
// out (n x k) += a^T (a is m x n) * b (m x k); optionally bias (1 x n) += column sums of a.
// `scratch` holds per-thread partials (grown as needed).
void AccumulateAtB(ConstMatrixMap a, ConstMatrixMap b, MatrixMap out, float* bias, std::vector<float>& scratch);

inline ConstMatrixMap ConstMap(const float* data, int64_t rows, int64_t cols) {
  return ConstMatrixMap(data, rows, cols);
}
inline ConstMatrixMap ConstMap(const MatrixMap& m) { return ConstMatrixMap(m.data(), m.rows(), m.cols()); }

// Grows `buffer` to at least `size` floats (never shrinks, so steady-state reuse is free).
inline float* Grow(std::vector<float>& buffer, std::size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

}  // namespace prefmarl::nn::internal
