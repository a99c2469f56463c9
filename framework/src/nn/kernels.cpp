#include "kernels.hpp"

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

void SerialABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  for (int64_t r = 0; r < a.rows(); r += kRowBlock) {
    const int64_t count = std::min(kRowBlock, a.rows() - r);
    if (accumulate) {
      out.middleRows(r, count).noalias() += a.middleRows(r, count) * b.transpose();
    } else {
      out.middleRows(r, count).noalias() = a.middleRows(r, count) * b.transpose();
    }
  }
}

void SerialAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  for (int64_t r = 0; r < a.rows(); r += kRowBlock) {
    const int64_t count = std::min(kRowBlock, a.rows() - r);
    if (accumulate) {
      out.middleRows(r, count).noalias() += a.middleRows(r, count) * b;
    } else {
      out.middleRows(r, count).noalias() = a.middleRows(r, count) * b;
    }
  }
}

void ProductABt(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  ParallelRows(a.rows(), 2.0 * a.cols() * b.rows(), [&](int64_t begin, int64_t end) {
    SerialABt(a.middleRows(begin, end - begin), b, out.middleRows(begin, end - begin), accumulate);
  });
}

void ProductAB(const ConstRef& a, const ConstRef& b, MutableRef out, bool accumulate) {
  ParallelRows(a.rows(), 2.0 * a.cols() * b.cols(), [&](int64_t begin, int64_t end) {
    SerialAB(a.middleRows(begin, end - begin), b, out.middleRows(begin, end - begin), accumulate);
  });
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
    MatrixMap part(partials + c * partial_size, n, k);
    Eigen::Map<Eigen::RowVectorXf> part_bias(partials + c * partial_size + n * k, n);
    part.setZero();
    part_bias.setZero();
    for (int64_t r = begin; r < end; r += kRowBlock) {
      const int64_t count = std::min(kRowBlock, end - r);
      part.noalias() += a.middleRows(r, count).transpose() * b.middleRows(r, count);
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
