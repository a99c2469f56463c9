// The matrix-product kernels, through the affine layer that uses all three of them (forward
// x W^T + b, input gradient g W, weight gradient g^T x and bias gradient), against sums in double
// precision, over shapes that reach every path: few output columns (dot products), partial
// vectors, several column blocks, row counts that are not multiples of a tile, one row.
#include <gtest/gtest.h>

#include <ostream>
#include <tuple>

#include "prefmarl/nn/ops.hpp"
#include "test_util.hpp"

namespace prefmarl::nn {
namespace {

using testing::Random;

struct AffineCase {
  int rows, in, out;
};
std::ostream& operator<<(std::ostream& os, const AffineCase& c) {
  return os << c.rows << " rows, " << c.in << " -> " << c.out;
}

class AffineProducts : public ::testing::TestWithParam<AffineCase> {};

TEST_P(AffineProducts, MatchDoublePrecisionSums) {
  const auto [rows, in, out] = GetParam();
  Parameter x = Random("x", rows, in, 1), w = Random("w", out, in, 2), b = Random("b", 1, out, 3),
            g = Random("g", rows, out, 4);
  Tape tape;
  const Var xv = tape.Param(x), y = Affine(xv, tape.Param(w), tape.Param(b));
  // loss = sum(y .* g), so dL/dy = g.
  tape.Backward(Sum(Mul(y, tape.Constant(g.value))));
  const MatrixMap value = tape.Value(y);
  const double tolerance = 1e-5 * (in + rows);
  for (int r = 0; r < rows; ++r) {
    for (int o = 0; o < out; ++o) {
      double sum = b.value(0, o);
      for (int i = 0; i < in; ++i) sum += static_cast<double>(x.value(r, i)) * w.value(o, i);
      ASSERT_NEAR(value(r, o), sum, tolerance) << "y(" << r << ", " << o << ")";
    }
    for (int i = 0; i < in; ++i) {
      double sum = 0.0;
      for (int o = 0; o < out; ++o) sum += static_cast<double>(g.value(r, o)) * w.value(o, i);
      ASSERT_NEAR(x.grad(r, i), sum, tolerance) << "dx(" << r << ", " << i << ")";
    }
  }
  for (int o = 0; o < out; ++o) {
    double bias_sum = 0.0;
    for (int r = 0; r < rows; ++r) bias_sum += g.value(r, o);
    ASSERT_NEAR(b.grad(0, o), bias_sum, tolerance) << "db(" << o << ")";
    for (int i = 0; i < in; ++i) {
      double sum = 0.0;
      for (int r = 0; r < rows; ++r) sum += static_cast<double>(g.value(r, o)) * x.value(r, i);
      ASSERT_NEAR(w.grad(o, i), sum, tolerance) << "dw(" << o << ", " << i << ")";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, AffineProducts,
                         ::testing::Values(AffineCase{1, 1, 1}, AffineCase{7, 54, 3}, AffineCase{13, 64, 1},
                                           AffineCase{6, 17, 4}, AffineCase{5, 16, 5}, AffineCase{37, 54, 64},
                                           AffineCase{12, 64, 65}, AffineCase{301, 70, 130},
                                           AffineCase{2000, 33, 17}, AffineCase{3, 300, 2}));

// Each row of a product is computed alone, so the forward value and the input gradient are
// bitwise the same whatever the number of threads.
TEST(AffineProducts, RowResultsDoNotDependOnTheThreadCount) {
  Parameter x = Random("x", 4001, 54, 5), w = Random("w", 64, 54, 6), b = Random("b", 1, 64, 7),
            g = Random("g", 4001, 64, 8);
  auto run = [&](int threads) {
    SetNumThreads(threads);
    x.grad.setZero();
    Tape tape;
    const Var y = Affine(tape.Param(x), tape.Param(w), tape.Param(b));
    tape.Backward(Sum(Mul(y, tape.Constant(g.value))));
    return std::make_tuple(Matrix(tape.Value(y)), Matrix(x.grad));
  };
  const auto [y1, dx1] = run(1);
  const auto [y3, dx3] = run(3);
  SetNumThreads(0);
  EXPECT_TRUE(y1 == y3);
  EXPECT_TRUE(dx1 == dx3);
}

}  // namespace
}  // namespace prefmarl::nn
