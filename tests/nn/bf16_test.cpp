// The bfloat16 products (nn/bf16.hpp): on rounded factors they are float32's products (only the
// order of the sums differs), every edge of the kernel's tiles included; the GRU step stays near
// float32's; a training tape is refused. Skipped where the CPU lacks AVX-512 BF16.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/bf16.hpp"
#include "prefmarl/nn/recurrent.hpp"
#include "prefmarl/testing/nn_problems.hpp"

namespace prefmarl::nn {
namespace {

using testing::RandomMatrix;

// m with every element rounded to the nearest bfloat16 (ties to even).
Matrix RoundedToBf16(Matrix m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const uint32_t bits = std::bit_cast<uint32_t>(m.data()[i]);
    m.data()[i] = std::bit_cast<float>(((bits + 0x7FFFu + ((bits >> 16) & 1u)) >> 16) << 16);
  }
  return m;
}

float LargestDifference(const Matrix& a, const Matrix& b) { return (a - b).cwiseAbs().maxCoeff(); }

class Bf16Products : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!Bf16ProductsSupported()) GTEST_SKIP() << "this CPU has no AVX-512 BF16 instructions";
  }
};

TEST_F(Bf16Products, EqualFloat32ProductsOfTheRoundedFactors) {
  struct Shape {
    int rows, in, out;
  };
  // An odd depth, columns past one vector and past a tile of four, rows past a tile of six.
  for (const Shape s : {Shape{13, 33, 70}, Shape{1, 1, 1}, Shape{7, 64, 192}, Shape{300, 16, 17}}) {
    const Matrix x = RandomMatrix(s.rows, s.in, 1), w = RandomMatrix(s.out, s.in, 2), b = RandomMatrix(1, s.out, 3);
    const Matrix rounded_x = RoundedToBf16(x), rounded_w = RoundedToBf16(w);
    Bf16Weight packed;
    packed.Pack(w);
    Tape tape(Tape::Mode::kInference);
    const Var reference = Affine(tape.Constant(rounded_x), tape.Constant(rounded_w), tape.Constant(b));
    const Var y = AffineBf16(tape.Constant(x), packed, tape.Constant(b));
    const Var no_bias = AffineBf16(tape.Constant(x), packed, Var{});
    const Var tanh = AffineActivationBf16(tape.Constant(x), packed, tape.Constant(b), Activation::kTanh);
    const std::string shape = std::to_string(s.rows) + " x " + std::to_string(s.in) + " -> " + std::to_string(s.out);
    EXPECT_LE(LargestDifference(y.value(), reference.value()), 1e-5f * static_cast<float>(s.in)) << shape;
    EXPECT_LE(LargestDifference(no_bias.value(), (reference.value().rowwise() - b.row(0)).eval()),
              1e-5f * static_cast<float>(s.in))
        << shape;
    EXPECT_EQ(tanh.value(), y.value().array().tanh().matrix()) << shape;
  }
}

TEST_F(Bf16Products, GruStepStaysNearTheFloat32Step) {
  constexpr int kRows = 50, kInput = 37, kHidden = 24;
  const Matrix x = RandomMatrix(kRows, kInput, 4), h = RandomMatrix(kRows, kHidden, 5);
  const Matrix w_ih = 0.3f * RandomMatrix(3 * kHidden, kInput, 6), w_hh = 0.3f * RandomMatrix(3 * kHidden, kHidden, 7);
  const Matrix b_ih = RandomMatrix(1, 3 * kHidden, 8), b_hh = RandomMatrix(1, 3 * kHidden, 9);
  Bf16Weight packed_ih, packed_hh;
  packed_ih.Pack(w_ih);
  packed_hh.Pack(w_hh);
  Tape tape(Tape::Mode::kInference);
  const Var exact = GruCell(tape.Constant(x), tape.Constant(h), tape.Constant(w_ih), tape.Constant(w_hh),
                            tape.Constant(b_ih), tape.Constant(b_hh));
  const Var approximate = GruSequenceBf16(tape.Constant(x), tape.Constant(h), packed_ih, packed_hh, tape.Constant(b_ih),
                                          tape.Constant(b_hh), Var{}, 1);
  const float difference = LargestDifference(approximate.value(), exact.value());
  EXPECT_GT(difference, 0.0f);  // the products did run in bfloat16
  EXPECT_LT(difference, 2e-2f);
}

TEST_F(Bf16Products, ATrainingTapeIsRefused) {
  Bf16Weight packed;
  packed.Pack(RandomMatrix(4, 3, 1));
  Tape tape;
  const Matrix x = RandomMatrix(2, 3, 2);
  try {
    AffineBf16(tape.Constant(x), packed, Var{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "nn::AffineBf16: bfloat16 products are for inference tapes only");
  }
}

}  // namespace
}  // namespace prefmarl::nn
