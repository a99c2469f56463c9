// The bfloat16 product kernel (gemm.hpp): AVX-512 BF16 instructions by per-function target
// attributes, so that only code that checked the CPU (nn/bf16.hpp) ever runs them.
#include <immintrin.h>

#include <algorithm>
#include <array>

#include "gemm.hpp"

#define PREFMARL_BF16_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16")))

namespace prefmarl::nn::internal {
namespace {

// The tile of gemm.cpp: 6 rows by 4 vectors of 16 columns, 24 accumulators in registers.
constexpr int kLanes = static_cast<int>(kPanelLanes);
constexpr int kBf16TileRows = 6;
constexpr int kBf16TileVecs = 4;
constexpr int64_t kBf16BlockCols = kBf16TileVecs * kPanelLanes;

PREFMARL_BF16_TARGET inline __mmask16 FirstLanes(int n) {
  return n >= kLanes ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << n) - 1u);
}

// Rounds `rows` rows of `depth` floats to bfloat16 (nearest even), two per 32-bit pair, with a
// zero after the last of an odd depth: rows of `pair_count` pairs.
PREFMARL_BF16_TARGET void RoundRows(const float* a, int64_t a_stride, int64_t rows, int64_t depth, uint32_t* pairs) {
  const int64_t pair_count = (depth + 1) / 2;
  for (int64_t r = 0; r < rows; ++r) {
    const float* row = a + r * a_stride;
    uint32_t* out = pairs + r * pair_count;
    for (int64_t d = 0; d < depth; d += 2 * kPanelLanes) {
      const int left = static_cast<int>(std::min<int64_t>(2 * kLanes, depth - d));
      const __m512 low = _mm512_maskz_loadu_ps(FirstLanes(left), row + d);
      const __m512 high = _mm512_maskz_loadu_ps(FirstLanes(std::max(0, left - kLanes)), row + d + kPanelLanes);
      const __m512i both = reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(high, low));
      _mm512_mask_storeu_epi32(out + d / 2, FirstLanes((left + 1) / 2), both);
    }
  }
}

template <int R, int NV>
PREFMARL_BF16_TARGET void Bf16Tile(const uint32_t* a, int64_t pair_count, const uint32_t* panel, int64_t panel_stride,
                                   int ncols, float* c, int64_t c_stride, bool accumulate, const float* bias) {
  __m512 acc[R][NV];
  for (int v = 0; v < NV; ++v) {
    const __mmask16 lanes = FirstLanes(ncols - v * kPanelLanes);
    for (int r = 0; r < R; ++r) {
      const float* source = accumulate ? c + r * c_stride : bias;
      acc[r][v] = source ? _mm512_maskz_loadu_ps(lanes, source + v * kPanelLanes) : _mm512_setzero_ps();
    }
  }
  for (int64_t p = 0; p < pair_count; ++p) {
    __m512bh w[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) {
      w[v] = reinterpret_cast<__m512bh>(_mm512_loadu_si512(panel + p * panel_stride + v * kPanelLanes));
    }
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
      const __m512bh x = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(a[r * pair_count + p])));
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_dpbf16_ps(acc[r][v], x, w[v]);
    }
  }
  for (int v = 0; v < NV; ++v) {
    const __mmask16 lanes = FirstLanes(ncols - v * kPanelLanes);
    for (int r = 0; r < R; ++r) _mm512_mask_storeu_ps(c + r * c_stride + v * kPanelLanes, lanes, acc[r][v]);
  }
}

using Bf16TileFn = void (*)(const uint32_t*, int64_t, const uint32_t*, int64_t, int, float*, int64_t, bool,
                            const float*);
template <int R>
constexpr std::array<Bf16TileFn, kBf16TileVecs> Bf16TilesOfHeight() {
  return {&Bf16Tile<R, 1>, &Bf16Tile<R, 2>, &Bf16Tile<R, 3>, &Bf16Tile<R, 4>};
}
constexpr std::array<std::array<Bf16TileFn, kBf16TileVecs>, kBf16TileRows> kBf16Tiles = {
    Bf16TilesOfHeight<1>(), Bf16TilesOfHeight<2>(), Bf16TilesOfHeight<3>(),
    Bf16TilesOfHeight<4>(), Bf16TilesOfHeight<5>(), Bf16TilesOfHeight<6>()};

}  // namespace

PREFMARL_BF16_TARGET void Bf16Product(const float* a, int64_t a_stride, int64_t rows, int64_t depth,
                                      const uint32_t* panel, int64_t panel_stride, int64_t cols, float* c,
                                      int64_t c_stride, bool accumulate, const float* bias, uint32_t* pairs) {
  RoundRows(a, a_stride, rows, depth, pairs);
  const int64_t pair_count = (depth + 1) / 2;
  for (int64_t i = 0; i < rows; i += kBf16TileRows) {
    const int height = static_cast<int>(std::min<int64_t>(kBf16TileRows, rows - i));
    for (int64_t j = 0; j < cols; j += kBf16BlockCols) {
      const int ncols = static_cast<int>(std::min(kBf16BlockCols, cols - j));
      const int vectors = (ncols + kPanelLanes - 1) / kPanelLanes;
      kBf16Tiles[height - 1][vectors - 1](pairs + i * pair_count, pair_count, panel + j, panel_stride, ncols,
                                          c + i * c_stride + j, c_stride, accumulate, bias ? bias + j : nullptr);
    }
  }
}

}  // namespace prefmarl::nn::internal
