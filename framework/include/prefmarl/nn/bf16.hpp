// Inference in bfloat16 products (AVX-512 BF16): weights rounded to bfloat16 once, activations
// rounded per product, every sum and everything outside the products in float32. About three
// significant digits per factor instead of seven: for a network whose float32 result is the
// reference, a cheaper approximation of it (each model documents the error it measured).
//
// Only on an inference tape (the operations record no backward pass) and only on a CPU with the
// instructions (Bf16ProductsSupported); the rest of the build needs no BF16 compiler flags.
#pragma once

#include <cstdint>
#include <vector>

#include "prefmarl/nn/ops.hpp"

namespace prefmarl::nn {

// Whether this CPU has AVX-512 BF16 (the operations below throw prefmarl::Error where not).
bool Bf16ProductsSupported();

// A weight (out x in, nn.Linear's layout) rounded to bfloat16 and laid out for the kernel. Pack()
// reuses its storage, so packing the same shapes again allocates nothing.
class Bf16Weight {
 public:
  void Pack(const Matrix& weight);
  int Rows() const { return static_cast<int>(rows_); }
  int Cols() const { return static_cast<int>(cols_); }
  // Pairs of depth (input) elements per column: element (p, j) holds w(j, 2p) and w(j, 2p + 1).
  const uint32_t* Panel() const { return panel_.data(); }
  int64_t PanelStride() const { return stride_; }
  int64_t DepthPairs() const { return (cols_ + 1) / 2; }

 private:
  std::vector<uint32_t> panel_;
  int64_t rows_ = 0, cols_ = 0, stride_ = 0;
};

// Affine(x, w, b) and AffineActivation(x, w, b, activation) with the products in bfloat16; b as
// there (1 x out, or an invalid Var).
Var AffineBf16(Var x, const Bf16Weight& w, Var b);
Var AffineActivationBf16(Var x, const Bf16Weight& w, Var b, Activation activation);
// GruSequence (nn/recurrent.hpp) with both products in bfloat16: w_ih and w_hh are the packed
// copies of the weights the float32 operation would take.
Var GruSequenceBf16(Var x, Var h0, const Bf16Weight& w_ih, const Bf16Weight& w_hh, Var b_ih, Var b_hh, Var mask,
                    int steps);

}  // namespace prefmarl::nn
