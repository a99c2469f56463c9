#include "kernels.hpp"

#include "gemm.hpp"

#include <memory>

#include "prefmarl/core/parallel.hpp"

namespace prefmarl::nn {
namespace internal {
namespace {
// Set on a thread while it runs a chunk of a split: work it starts stays on it (the pool is not
// reentrant).
thread_local bool inside_chunk = false;
}  // namespace
}  // namespace internal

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

void ParallelForImpl(int64_t n, double cost_per_item, const std::function<void(int64_t, int64_t)>& body) {
  internal::ParallelRows(n, cost_per_item, body);
}

void ParallelChunksImpl(int chunks, const std::function<void(int64_t, int64_t)>& body) {
  if (chunks <= 1 || internal::inside_chunk) {
    body(0, chunks);
    return;
  }
  Pool().ParallelFor(chunks, [&body](int64_t begin, int64_t end) {
    // Restored on the way out, also when the body throws: a stuck flag would leave the thread
    // running every later split alone.
    struct InsideChunk {
      InsideChunk() { internal::inside_chunk = true; }
      ~InsideChunk() { internal::inside_chunk = false; }
    } inside;
    body(begin, end);
  });
}

namespace internal {

int RowChunks(int64_t rows, double flops_per_row) {
  const int threads = NumThreads();
  if (threads == 1 || inside_chunk || rows < 2 || static_cast<double>(rows) * flops_per_row < kMinParallelFlops) {
    return 1;
  }
  return static_cast<int>(std::min<int64_t>(threads, rows));
}

namespace {

// The calling thread's panel buffer: grown as needed and never shrunk, so a warmed-up step
// allocates nothing.
Buffer& ThreadPanel() {
  thread_local Buffer buffer;
  return buffer;
}

// The right operand of a product in the form the kernels read (gemm.hpp): a panel, or for
// C = A * B^T with few columns, B itself for dot products.
struct RightOperand {
  const float* data;
  int64_t stride;
  int64_t depth, cols;
  bool dots;
};

// The panel, when one is needed, is written into `memory`.
RightOperand PrepareABt(const ConstRef& b, Buffer& memory = ThreadPanel()) {
  if (b.rows() <= kMaxDotColumns) return {b.data(), b.outerStride(), b.cols(), b.rows(), true};
  float* panel = Grow(memory, static_cast<std::size_t>(PaddedCols(b.rows()) * b.cols()));
  PackPanelTransposed(b.data(), b.outerStride(), b.rows(), b.cols(), panel);
  return {panel, PaddedCols(b.rows()), b.cols(), b.rows(), false};
}

RightOperand PrepareAB(const ConstRef& b, Buffer& memory = ThreadPanel()) {
  if (b.cols() % kPanelLanes == 0) return {b.data(), b.outerStride(), b.rows(), b.cols(), false};
  float* panel = Grow(memory, static_cast<std::size_t>(PaddedCols(b.cols()) * b.rows()));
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

// Rows [begin, begin + count) of the gradient at a layer's pre-activation, per thread.
float* ThreadRows(std::size_t size) {
  thread_local Buffer buffer;
  return Grow(buffer, size);
}

// partial (n x k) += d^T b for the rows of b and as many rows of d (n wide, row stride
// d_stride), each when not null: partial_bias (1 x n) += the column sums of those rows of d.
void AddTransposedProduct(const float* d, int64_t n, int64_t d_stride, const ConstRef& b_rows, float* partial,
                          float* partial_bias) {
  const int64_t count = b_rows.rows(), k = b_rows.cols();
  if (partial) {
    const RightOperand rows = PrepareAB(b_rows);
    PanelProduct({d, 1, d_stride}, n, count, rows.data, rows.stride, k, partial, k, true, nullptr);
  }
  if (partial_bias) {
    for (int64_t r = 0; r < count; ++r) {
      for (int64_t j = 0; j < n; ++j) partial_bias[j] += d[r * d_stride + j];
    }
  }
}

// Adds the per-thread partials (n x k weights, then n biases) into the gradients (either may be
// null) in thread order.
void AddPartials(const float* partials, int chunks, int64_t n, int64_t k, float* grad_w, int64_t grad_w_stride,
                 float* grad_b) {
  const int64_t size = n * k + n;
  for (int c = 0; c < chunks; ++c) {
    const float* part = partials + c * size;
    if (grad_w) {
      for (int64_t i = 0; i < n; ++i) {
        for (int64_t j = 0; j < k; ++j) grad_w[i * grad_w_stride + j] += part[i * k + j];
      }
    }
    if (grad_b) {
      for (int64_t j = 0; j < n; ++j) grad_b[j] += part[n * k + j];
    }
  }
}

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
    std::fill(part, part + partial_size, 0.0f);
    for (int64_t r = begin; r < end; r += kDepthBlock) {
      const int64_t count = std::min(kDepthBlock, end - r);
      AddTransposedProduct(a.data() + r * a.outerStride(), n, a.outerStride(), b.middleRows(r, count), part,
                           bias ? part + n * k : nullptr);
    }
  });
  AddPartials(partials, chunks, n, k, out.data(), out.outerStride(), bias);
}

void DenseForward(const ConstRef& a, const ConstRef& w, const float* bias, MutableRef out,
                  FunctionRef<void(int64_t begin, int64_t end)> after) {
  const RightOperand right = PrepareABt(w);
  ParallelRows(a.rows(), 2.0 * right.depth * right.cols, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; r += kDepthBlock) {
      const int64_t block_end = std::min(end, r + kDepthBlock);
      MultiplyRows(a, right, out, r, block_end, false, bias);
      after(r, block_end);
    }
  });
}

void DenseBackward(const ConstRef& a, const ConstRef& w, const PreActivationGrad& local, const DenseGrads& grads,
                   Buffer& scratch) {
  const int64_t m = a.rows(), k = a.cols(), n = w.rows();
  const int chunks = RowChunks(m, 4.0 * n * k);
  const int64_t partial_size = n * k + n;
  float* partials = Grow(scratch, static_cast<std::size_t>(partial_size * chunks));
  // Not the thread's panel: the weight-gradient products below pack blocks of `a` into that.
  thread_local Buffer weight_panel;
  const RightOperand weights = PrepareAB(w, weight_panel);
  ParallelChunks(chunks, [&](int c) {
    const auto [begin, end] = ChunkRange(m, chunks, c);
    float* part = partials + c * partial_size;
    std::fill(part, part + partial_size, 0.0f);
    float* scratch_rows = ThreadRows(static_cast<std::size_t>(kDepthBlock * n));
    for (int64_t r = begin; r < end; r += kDepthBlock) {
      const int64_t count = std::min(kDepthBlock, end - r);
      const float* d = local(r, count, scratch_rows);
      if (grads.grad_a) {
        PanelProduct({d, n, 1}, count, n, weights.data, weights.stride, k, grads.grad_a + r * k, k,
                     grads.accumulate_a, nullptr);
      }
      if (grads.grad_w || grads.grad_b) {
        AddTransposedProduct(d, n, n, a.middleRows(r, count), grads.grad_w ? part : nullptr,
                             grads.grad_b ? part + n * k : nullptr);
      }
    }
  });
  AddPartials(partials, chunks, n, k, grads.grad_w, k, grads.grad_b);
}

}  // namespace internal
}  // namespace prefmarl::nn
