#include "prefmarl/core/parallel.hpp"

#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <utility>

#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace {

// How long a waiting thread spins before it sleeps in the kernel.
constexpr std::chrono::microseconds kSpinTime{20};

inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Returns once `value` no longer holds `old`.
template <typename T>
void AwaitChange(const std::atomic<T>& value, T old) {
  const auto spin_until = std::chrono::steady_clock::now() + kSpinTime;
  for (int i = 1; value.load(std::memory_order_acquire) == old; ++i) {
    CpuRelax();
    if (i % 64 == 0 && std::chrono::steady_clock::now() > spin_until) {
      while (value.load(std::memory_order_acquire) == old) value.wait(old, std::memory_order_acquire);
      return;
    }
  }
}

// Chunk `index` of `parts` equal chunks of [0, n).
std::pair<int64_t, int64_t> Chunk(int64_t n, int parts, int index) {
  return {n * index / parts, n * (index + 1) / parts};
}

}  // namespace

ProcessCores ThisProcessCores() {
  ProcessCores cores;
  cpu_set_t mask;
  CPU_ZERO(&mask);
  cores.in_affinity_mask = sched_getaffinity(0, sizeof(mask), &mask) == 0
                               ? CPU_COUNT(&mask)
                               : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE")) {
    char* end = nullptr;
    const long ranks = std::strtol(local, &end, 10);
    if (end != local && *end == '\0' && ranks >= 1 && ranks <= 1 << 20) cores.local_ranks = static_cast<int>(ranks);
  }
  return cores;
}

int ResolveThreadCount(int requested, const ProcessCores& cores) {
  if (requested > 0) return requested;
  return std::max(1, cores.in_affinity_mask / std::max(1, cores.local_ranks));
}

int ResolveThreadCount(int requested) {
  const ProcessCores cores = ThisProcessCores();
  const int threads = ResolveThreadCount(requested, cores);
  if (requested <= 0 && cores.local_ranks > 1) {
    static std::once_flag said;
    std::call_once(said, [&] {
      Log().info("threads: {} per rank by default, the cores of its affinity mask ({}) shared among the ranks on "
                 "this node ({}, OMPI_COMM_WORLD_LOCAL_SIZE); set algorithm.params.threads and "
                 "environment.params.num_threads to choose",
                 threads, cores.in_affinity_mask, cores.local_ranks);
    });
  }
  return threads;
}

ThreadPool::ThreadPool(int num_threads) {
  num_threads_ = ResolveThreadCount(num_threads);
  for (int i = 1; i < num_threads_; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true, std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::ParallelFor(int64_t n, const std::function<void(int64_t, int64_t)>& body) {
  if (n <= 0) return;
  const int parts = static_cast<int>(std::min<int64_t>(num_threads_, n));
  if (parts == 1) {
    body(0, n);
    return;
  }
  body_ = &body;
  n_ = n;
  pending_.store(num_threads_ - 1, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  std::exception_ptr own_error;
  try {
    const auto [begin, end] = Chunk(n, num_threads_, 0);
    if (begin < end) body(begin, end);
  } catch (...) {
    own_error = std::current_exception();
  }
  for (int left = pending_.load(std::memory_order_acquire); left != 0; left = pending_.load(std::memory_order_acquire)) {
    AwaitChange(pending_, left);
  }
  body_ = nullptr;
  std::exception_ptr worker_error;
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    worker_error = std::exchange(error_, nullptr);
  }
  if (own_error) std::rethrow_exception(own_error);
  if (worker_error) std::rethrow_exception(worker_error);
}

void ThreadPool::WorkerLoop(int worker_index) {
  uint64_t seen = 0;
  for (;;) {
    AwaitChange(generation_, seen);
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    try {
      const auto [begin, end] = Chunk(n_, num_threads_, worker_index);
      if (begin < end) (*body_)(begin, end);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

}  // namespace prefmarl
