// Single-threaded matrix-product kernels of the NN core (private to prefmarl_nn), written for the
// shapes networks here have: many rows (samples) against narrow weights (tens to a few hundred
// columns), where a general BLAS spends much of its time packing and in edge cases.
//
// Every product is C (rows x cols) = or += A (rows x depth) * P (depth x cols): the row-major
// panel P is read in full 16-float vectors, so it is either a packed copy whose row stride is a
// multiple of 16 (PackPanel, PackPanelTransposed; columns beyond `cols` zero) or a matrix whose
// rows are readable that far. Rows of C are computed independently and each sums over the depth
// in order, so a row's result never depends on how rows are split over threads or on addresses.
#pragma once

#include <cstdint>

namespace prefmarl::nn::internal {

inline constexpr int64_t kPanelLanes = 16;
inline int64_t PaddedCols(int64_t cols) { return (cols + kPanelLanes - 1) / kPanelLanes * kPanelLanes; }

// Element (i, d) of A is a[i * row_stride + d * depth_stride]: A itself (depth_stride 1) or the
// transpose of a row-major matrix (row_stride 1).
struct Operand {
  const float* data;
  int64_t row_stride, depth_stride;
};

// C = A * P (+ bias, a row of `cols`, when not null) or, with `accumulate`, C += A * P (no bias).
void PanelProduct(Operand a, int64_t rows, int64_t depth, const float* panel, int64_t panel_stride, int64_t cols,
                  float* c, int64_t c_stride, bool accumulate, const float* bias);

// The same as PanelProduct for C = A * B^T with few columns (B cols x depth): one dot product per
// element, vectorised along the depth, instead of panel vectors that would be mostly padding.
inline constexpr int64_t kMaxDotColumns = 4;
void DotProducts(const float* a, int64_t a_stride, int64_t rows, int64_t depth, const float* b, int64_t b_stride,
                 int64_t cols, float* c, int64_t c_stride, bool accumulate, const float* bias);

// Copies the depth x cols matrix b (row stride b_stride) into `panel` with row stride
// PaddedCols(cols), zero beyond cols.
void PackPanel(const float* b, int64_t b_stride, int64_t depth, int64_t cols, float* panel);
// Same for the transpose of the cols x depth matrix b: panel(d, j) = b(j, d).
void PackPanelTransposed(const float* b, int64_t b_stride, int64_t cols, int64_t depth, float* panel);

// The bfloat16 product (nn/bf16.hpp; gemm_bf16.cpp, compiled for AVX-512 BF16 by function
// attributes): C = A * W^T (+ bias, or C += with `accumulate`) for `rows` rows of A (float32,
// rounded to bfloat16 into `pairs`, room for rows x depth_pairs) against W packed as depth pairs
// (panel(p, j) = w(j, 2p), w(j, 2p + 1); row stride panel_stride >= PaddedCols(cols), zero
// beyond cols). Each element sums its pairs in depth order in float32.
void Bf16Product(const float* a, int64_t a_stride, int64_t rows, int64_t depth, const uint32_t* panel,
                 int64_t panel_stride, int64_t cols, float* c, int64_t c_stride, bool accumulate, const float* bias,
                 uint32_t* pairs);

}  // namespace prefmarl::nn::internal
