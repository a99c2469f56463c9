#include "prefmarl/nn/bf16.hpp"

#include <bit>

#include "gemm.hpp"
#include "kernels.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::nn {

namespace {

// float32 to bfloat16, nearest even: what the kernel's conversion of activations does.
uint32_t RoundToBf16(float value) {
  const uint32_t bits = std::bit_cast<uint32_t>(value);
  return (bits + 0x7FFFu + ((bits >> 16) & 1u)) >> 16;
}

// Rows of a product per block: the rounded rows and their outputs stay in cache.
constexpr int64_t kBf16RowBlock = 128;

}  // namespace

bool Bf16ProductsSupported() {
  static const bool supported = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                                __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bf16");
  return supported;
}

void Bf16Weight::Pack(const Matrix& weight) {
  rows_ = weight.rows();
  cols_ = weight.cols();
  stride_ = internal::PaddedCols(rows_);
  panel_.assign(static_cast<std::size_t>(DepthPairs() * stride_), 0u);
  for (int64_t p = 0; p < DepthPairs(); ++p) {
    for (int64_t j = 0; j < rows_; ++j) {
      const uint32_t low = RoundToBf16(weight(j, 2 * p));
      const uint32_t high = 2 * p + 1 < cols_ ? RoundToBf16(weight(j, 2 * p + 1)) : 0u;
      panel_[static_cast<std::size_t>(p * stride_ + j)] = low | (high << 16);
    }
  }
}

namespace internal {

void RequireBf16Inference(const char* op, const Tape& tape) {
  if (tape.Recording()) throw Error(std::string("nn::") + op + ": bfloat16 products are for inference tapes only");
  if (!Bf16ProductsSupported()) throw Error(std::string("nn::") + op + ": this CPU has no AVX-512 BF16 instructions");
}

void Bf16ProductABt(const ConstRef& a, const Bf16Weight& w, MutableRef out, const float* bias, bool threaded,
                    const Activation* activation) {
  const auto rows_of = [&](int64_t begin, int64_t end) {
    thread_local std::vector<uint32_t> pairs;
    const std::size_t size = static_cast<std::size_t>(kBf16RowBlock * w.DepthPairs());
    if (pairs.size() < size) pairs.resize(size);
    MatrixMap y(out.data(), out.rows(), out.cols());
    for (int64_t r = begin; r < end; r += kBf16RowBlock) {
      const int64_t block_end = std::min(end, r + kBf16RowBlock);
      Bf16Product(a.data() + r * a.outerStride(), a.outerStride(), block_end - r, w.Cols(), w.Panel(), w.PanelStride(),
                  w.Rows(), out.data() + r * out.outerStride(), out.outerStride(), false, bias, pairs.data());
      if (activation) ActivateRows(y, r, block_end, *activation);
    }
  };
  if (threaded) {
    ParallelRows(a.rows(), 2.0 * w.Rows() * w.Cols(), rows_of);
  } else if (a.rows() > 0) {
    rows_of(0, a.rows());
  }
}

}  // namespace internal

namespace {

Var DenseBf16(const char* op, Var x, const Bf16Weight& w, Var b, const Activation* activation) {
  Tape& t = *x.tape;
  internal::RequireBf16Inference(op, t);
  if (x.cols() != w.Cols()) {
    internal::ShapeError(op, "input " + internal::ShapeText(x) + " does not match weight " + std::to_string(w.Rows()) +
                                 " x " + std::to_string(w.Cols()) + " (out x in)");
  }
  if (b.Valid() && (b.rows() != 1 || b.cols() != w.Rows())) {
    internal::ShapeError(op, "bias must be 1 x " + std::to_string(w.Rows()) + ", got " + internal::ShapeText(b));
  }
  const Var out = t.NewNode(x.rows(), w.Rows(), nullptr, {x, b});
  internal::Bf16ProductABt(internal::ValueOf(t, x.id), w, t.Value(out),
                           b.Valid() ? internal::ValueOf(t, b.id).data() : nullptr, true, activation);
  return out;
}

}  // namespace

Var AffineBf16(Var x, const Bf16Weight& w, Var b) { return DenseBf16("AffineBf16", x, w, b, nullptr); }

Var AffineActivationBf16(Var x, const Bf16Weight& w, Var b, Activation activation) {
  return DenseBf16("AffineActivationBf16", x, w, b, &activation);
}

}  // namespace prefmarl::nn
