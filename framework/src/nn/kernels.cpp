#include "kernels.hpp"

#include "gemm.hpp"

#include <memory>

#include "prefmarl/parallel.hpp"

namespace prefmarl::nn {
namespace {

// Below this many flops a product runs on the calling thread: waking a worker costs more.
constexpr double kMinParallelFlops = 2.0e5;

std::unique_ptr<ThreadPool>& PoolSlot() {
  static std::unique_ptr<ThreadPool> pool;
  return pool;
}

ThreadPool& Pool() {
  auto& pool = PoolSlot();
  if (!pool) pool = std::make_unique<ThreadPool>(0);
  return *pool;
}

}  // namespace

void SetNumThreads(int num_threads) { PoolSlot() = std::make_unique<ThreadPool>(num_threads); }
int NumThreads() { return Pool().NumThreads(); }

void ParallelFor(int64_t n, double cost_per_item, const std::function<void(int64_t, int64_t)>& body) {
  internal::ParallelRows(n, cost_per_item, body);
}

namespace internal {

int RowChunks(int64_t rows, double flops_per_row) {
  const int threads = NumThreads();
  if (threads == 1 || rows < 2 || static_cast<double>(rows) * flops_per_row < kMinParallelFlops) return 1;
  return static_cast<int>(std::min<int64_t>(threads, rows));
}

void ParallelChunksImpl(int chunks, const std::function<void(int64_t, int64_t)>& body) {
  if (chunks <= 1) {
    body(0, chunks);
    return;
  }
  Pool().ParallelFor(chunks, body);
}

namespace {

// The calling thread's panel buffer: grown as needed and never shrunk, so a warmed-up step
// allocates nothing.
float* ThreadPanel(std::size_t size) {
  thread_local Buffer buffer;
  return Grow(buffer, size);
}

// The right operand of a product in the form the kernels read (gemm.hpp): a panel, or for
// C = A * B^T with few columns, B itself for dot products.
struct RightOperand {
  const float* data;
  int64_t stride;
  int64_t depth, cols;
  bool dots;
};

RightOperand PrepareABt(const ConstRef& b) {
  if (b.rows() <= kMaxDotColumns) return {b.data(), b.outerStride(), b.cols(), b.rows(), true};
  float* panel = ThreadPanel(static_cast<std::size_t>(PaddedCols(b.rows()) * b.cols()));
  PackPanelTransposed(b.data(), b.outerStride(), b.rows(), b.cols(), panel);
  return {panel, PaddedCols(b.rows()), b.cols(), b.rows(), false};
}

RightOperand PrepareAB(const ConstRef& b) {
  if (b.cols() % kPanelLanes == 0) return {b.data(), b.outerStride(), b.rows(), b.cols(), false};
  float* panel = ThreadPanel(static_cast<std::size_t>(PaddedCols(b.cols()) * b.rows()));
  PackPanel(b.data(), b.outerStride(), b.rows(), b.cols(), panel);
  return {panel, PaddedCols(b.cols()), b.rows(), b.cols(), false};
}

// Rows [begin, end) of out = or += a * (the operand).
void MultiplyRows(const ConstRef& a, const RightOperand& b, MutableRef out, int64_t begin, int64_t end, bool accumulate,
                  const float* bias) {
  const float* rows = a.data() + begin * a.outerStride();
  float* c = out.data() + begin * out.outerStride();
  if (b.dots) {
    DotProducts(rows, a.outerStride(), end - begin, b.depth, b.data, b.stride, b.cols, c, out.outerStride(), accumulate,
                bias);
  } else {
    PanelProduct({rows, a.outerStride(), 1}, end - begin, b.depth, b.data, b.stride, b.cols, c, out.outerStride(),
                 accumulate, bias);
  }
}

void MultiplyParallel(const ConstRef& a, const RightOperand& b, MutableRef out, bool accumulate, const float* bias) {
  ParallelRows(a.rows(), 2.0 * b.depth * b.cols, [&](int64_t begin, int64_t end) {
    MultiplyRows(a, b, out, begin, end, accumulate, bias);
  });
}

// Rows of a and b per step of a weight gradient: a block of b (the panel) stays in L1.
constexpr int64_t kDepthBlock = 128;

}  // namespace

void SerialABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  MultiplyRows(a, PrepareABt(b), out, 0, a.rows(), accumulate, nullptr);
}

void SerialAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  MultiplyRows(a, PrepareAB(b), out, 0, a.rows(), accumulate, nullptr);
}

void ProductABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate, const float* bias) {
  MultiplyParallel(a, PrepareABt(b), out, accumulate, bias);
}

void ProductAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  MultiplyParallel(a, PrepareAB(b), out, accumulate, nullptr);
}

void WeightGrads(Tape& tape, const ConstRef& a, const ConstRef& b, int32_t w_id, int32_t b_id,
                 Buffer& scratch) {
  const bool bias_grad = b_id >= 0 && tape.NeedsGrad(b_id);
  if (tape.NeedsGrad(w_id)) {
    AccumulateAtB(a, b, tape.GradZeroed(w_id), bias_grad ? tape.GradZeroed(b_id).data() : nullptr, scratch);
  } else if (bias_grad) {
    tape.GradZeroed(b_id) += a.colwise().sum();
  }
}

void AccumulateAtB(const ConstRef& a, const ConstRef& b, MutableRef out, float* bias, Buffer& scratch) {
  const int64_t m = a.rows(), n = a.cols(), k = b.cols();
  const int chunks = RowChunks(m, 2.0 * n * k);
  const int64_t partial_size = n * k + n;
  float* partials = Grow(scratch, static_cast<std::size_t>(partial_size * chunks));
  ParallelChunks(chunks, [&](int c) {
    const auto [begin, end] = ChunkRange(m, chunks, c);
    float* part = partials + c * partial_size;
    Eigen::Map<Eigen::RowVectorXf> part_bias(part + n * k, n);
    std::fill(part, part + n * k, 0.0f);
    part_bias.setZero();
    for (int64_t r = begin; r < end; r += kDepthBlock) {
      const int64_t count = std::min(kDepthBlock, end - r);
      const RightOperand rows = PrepareAB(b.middleRows(r, count));
      // out(i, j) += sum over rows d of a(d, i) * b(d, j): A is a's transpose.
      PanelProduct({a.data() + r * a.outerStride(), 1, a.outerStride()}, n, count, rows.data, rows.stride, k, part, k,
                   true, nullptr);
      if (bias) part_bias += a.middleRows(r, count).colwise().sum();
    }
  });
  Eigen::Map<Eigen::RowVectorXf> bias_out(bias, bias ? n : 0);
  for (int c = 0; c < chunks; ++c) {
    out += MatrixMap(partials + c * partial_size, n, k);
    if (bias) bias_out += Eigen::Map<Eigen::RowVectorXf>(partials + c * partial_size + n * k, n);
  }
}

}  // namespace internal
}  // namespace prefmarl::nn
