// A small fixed thread pool for splitting index ranges (environments of a batch, rows of a
// matrix) over the cores. Work is split into contiguous chunks, one per thread, so that a result
// that is computed per index never depends on the thread count. Idle threads spin for a few
// microseconds before they sleep: a network pass is a quick series of parallel loops, and waking
// a sleeping thread for each would cost about as much as the loop.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace prefmarl {

// The cores a process has to itself: those of its affinity mask (a launcher or taskset may have
// narrowed it), shared with the other ranks on this node (Open MPI's OMPI_COMM_WORLD_LOCAL_SIZE;
// 1 when started alone).
struct ProcessCores {
  int in_affinity_mask = 1;
  int local_ranks = 1;
};
ProcessCores ThisProcessCores();

// `requested` threads when > 0, else the process's share of its cores: in_affinity_mask /
// local_ranks, at least 1. Two ranks on two cores get one thread each, not two.
int ResolveThreadCount(int requested, const ProcessCores& cores);

// ResolveThreadCount(requested, ThisProcessCores()). When the default is taken with several ranks
// on the node, the log says so once, and how to choose another.
int ResolveThreadCount(int requested);

class ThreadPool {
 public:
  // `num_threads` <= 0 means the process's share of its cores (ResolveThreadCount). One of the
  // threads is the caller's: a pool of 1 runs everything inline.
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int NumThreads() const { return num_threads_; }

  // Calls body(begin, end) on disjoint chunks covering [0, n), one chunk per thread, and waits.
  // An exception thrown by a body is rethrown here once all chunks are done (the caller's own
  // chunk's if it threw, else the first a worker's threw). Not reentrant: do not call ParallelFor
  // from inside a body.
  void ParallelFor(int64_t n, const std::function<void(int64_t, int64_t)>& body);

 private:
  void WorkerLoop(int worker_index);

  int num_threads_;
  std::vector<std::thread> workers_;
  const std::function<void(int64_t, int64_t)>* body_ = nullptr;
  int64_t n_ = 0;
  std::atomic<uint64_t> generation_{0};  // advanced to start a round of work (or to stop)
  std::atomic<int> pending_{0};          // workers still busy in the current round
  std::atomic<bool> stop_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;  // the first exception a worker's chunk threw in this round
};

}  // namespace prefmarl
