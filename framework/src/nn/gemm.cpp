#include "gemm.hpp"

#include <algorithm>
#include <array>
#include <cstring>

namespace prefmarl::nn::internal {
namespace {

// 16 floats in one GCC/Clang vector: one AVX-512 register, or two or four narrower ones when the
// build targets less. This file is compiled with -ffp-contract=fast so that a += x * p is one
// fused multiply-add (the same in every run of a build).
using Vec = float __attribute__((vector_size(64)));
static_assert(sizeof(Vec) == kPanelLanes * sizeof(float));

inline Vec Load(const float* p) {
  Vec v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void Store(float* p, const Vec& v) { std::memcpy(p, &v, sizeof v); }
// The first `n` floats of p (n < 16), zero beyond.
inline Vec LoadFirst(const float* p, int n) {
  float lanes[kPanelLanes] = {};
  std::memcpy(lanes, p, sizeof(float) * static_cast<std::size_t>(n));
  return Load(lanes);
}
inline void StoreFirst(float* p, const Vec& v, int n) {
  float lanes[kPanelLanes];
  Store(lanes, v);
  std::memcpy(p, lanes, sizeof(float) * static_cast<std::size_t>(n));
}

// A tile of R rows by NV vectors of columns: R x NV accumulators plus NV panel vectors and one
// broadcast stay in registers (6 x 4 + 4 + 1 of AVX-512's 32).
constexpr int kTileRows = 6;
constexpr int kTileVecs = 4;
constexpr int64_t kBlockCols = kTileVecs * kPanelLanes;

template <int R, int NV>
void Tile(Operand a, int64_t depth, const float* panel, int64_t panel_stride, int ncols, float* c, int64_t c_stride,
          bool accumulate, const float* bias) {
  Vec acc[R][NV];
  for (int v = 0; v < NV; ++v) {
    const int lanes = std::min<int>(kPanelLanes, ncols - v * kPanelLanes);
    for (int r = 0; r < R; ++r) {
      const float* source = accumulate ? c + r * c_stride : bias;
      if (!source) {
        acc[r][v] = Vec{};
      } else {
        acc[r][v] = lanes == kPanelLanes ? Load(source + v * kPanelLanes) : LoadFirst(source + v * kPanelLanes, lanes);
      }
    }
  }
  for (int64_t d = 0; d < depth; ++d) {
    Vec p[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) p[v] = Load(panel + d * panel_stride + v * kPanelLanes);
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
      const Vec x = Vec{} + a.data[r * a.row_stride + d * a.depth_stride];
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[r][v] += x * p[v];
    }
  }
  for (int v = 0; v < NV; ++v) {
    const int lanes = std::min<int>(kPanelLanes, ncols - v * kPanelLanes);
    for (int r = 0; r < R; ++r) {
      float* out = c + r * c_stride + v * kPanelLanes;
      if (lanes == kPanelLanes) {
        Store(out, acc[r][v]);
      } else {
        StoreFirst(out, acc[r][v], lanes);
      }
    }
  }
}

// Sum of the 16 lanes in a fixed order (halving), so the result is the same in every run.
inline float SumLanes(const Vec& v) {
  using Half = float __attribute__((vector_size(32)));
  using Quarter = float __attribute__((vector_size(16)));
  const Half h = __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7) +
                 __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15);
  const Quarter q = __builtin_shufflevector(h, h, 0, 1, 2, 3) + __builtin_shufflevector(h, h, 4, 5, 6, 7);
  return (q[0] + q[2]) + (q[1] + q[3]);
}

using TileFn = void (*)(Operand, int64_t, const float*, int64_t, int, float*, int64_t, bool, const float*);

template <int R>
constexpr std::array<TileFn, kTileVecs> TilesOfHeight() {
  return {&Tile<R, 1>, &Tile<R, 2>, &Tile<R, 3>, &Tile<R, 4>};
}
constexpr std::array<std::array<TileFn, kTileVecs>, kTileRows> kTiles = {
    TilesOfHeight<1>(), TilesOfHeight<2>(), TilesOfHeight<3>(),
    TilesOfHeight<4>(), TilesOfHeight<5>(), TilesOfHeight<6>()};

}  // namespace

void PanelProduct(Operand a, int64_t rows, int64_t depth, const float* panel, int64_t panel_stride, int64_t cols,
                  float* c, int64_t c_stride, bool accumulate, const float* bias) {
  for (int64_t i = 0; i < rows; i += kTileRows) {
    const int height = static_cast<int>(std::min<int64_t>(kTileRows, rows - i));
    const Operand tile_rows{a.data + i * a.row_stride, a.row_stride, a.depth_stride};
    for (int64_t j = 0; j < cols; j += kBlockCols) {
      const int ncols = static_cast<int>(std::min(kBlockCols, cols - j));
      const int vectors = (ncols + kPanelLanes - 1) / kPanelLanes;
      kTiles[height - 1][vectors - 1](tile_rows, depth, panel + j, panel_stride, ncols, c + i * c_stride + j, c_stride,
                                      accumulate, bias ? bias + j : nullptr);
    }
  }
}

void DotProducts(const float* a, int64_t a_stride, int64_t rows, int64_t depth, const float* b, int64_t b_stride,
                 int64_t cols, float* c, int64_t c_stride, bool accumulate, const float* bias) {
  const int64_t full = depth / kPanelLanes * kPanelLanes;
  const int tail = static_cast<int>(depth - full);
  for (int64_t i = 0; i < rows; ++i) {
    const float* row = a + i * a_stride;
    for (int64_t j = 0; j < cols; ++j) {
      const float* weights = b + j * b_stride;
      Vec acc{};
      for (int64_t d = 0; d < full; d += kPanelLanes) acc += Load(row + d) * Load(weights + d);
      if (tail) acc += LoadFirst(row + full, tail) * LoadFirst(weights + full, tail);
      float& out = c[i * c_stride + j];
      out = SumLanes(acc) + (accumulate ? out : bias ? bias[j] : 0.0f);
    }
  }
}

void PackPanel(const float* b, int64_t b_stride, int64_t depth, int64_t cols, float* panel) {
  const int64_t stride = PaddedCols(cols);
  for (int64_t d = 0; d < depth; ++d) {
    std::copy_n(b + d * b_stride, cols, panel + d * stride);
    std::fill(panel + d * stride + cols, panel + (d + 1) * stride, 0.0f);
  }
}

void PackPanelTransposed(const float* b, int64_t b_stride, int64_t cols, int64_t depth, float* panel) {
  const int64_t stride = PaddedCols(cols);
  for (int64_t d = 0; d < depth; ++d) {
    for (int64_t j = 0; j < cols; ++j) panel[d * stride + j] = b[j * b_stride + d];
    std::fill(panel + d * stride + cols, panel + (d + 1) * stride, 0.0f);
  }
}

}  // namespace prefmarl::nn::internal
